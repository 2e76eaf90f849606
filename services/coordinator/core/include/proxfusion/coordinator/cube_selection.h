#pragma once
// Which cube to verify next by touch. Three touched centroids that lie nearly on one line fix the
// rotation about that line poorly, and the calibration service then falls back to the averaged
// translation (a degenerate set); a random order (the paper's) hits such sets now and then. The
// spread order keeps the first pick random and then takes, each time, the cube that makes the
// verified set the best conditioned for a rigid fit.
#include <optional>
#include <vector>

#include "proxfusion/common/geometry.h"

namespace proxfusion::coordinator {

enum class VerifyOrder {
  kRandom,  ///< `random_order` as it is
  kSpread,  ///< first of `random_order`, then the widest-spread set (see next_cube_to_verify)
};

/// The index (into `positions`, base frame, m) of the next cube to verify, or nothing when every
/// cube is marked in `verified` or in `failed` (masks over `positions`; shorter masks count as
/// false). kSpread scores a candidate by the second-largest singular value of the centred set
/// verified + candidate (its in-plane width: 0 for collinear sets), the largest one (its length)
/// breaking ties, so the second cube is the farthest from the first, and the third the farthest
/// from their line. `random_order` is a permutation of the indices (drawn from the seed).
std::optional<size_t> next_cube_to_verify(const std::vector<Vector3>& positions, const std::vector<bool>& verified,
                                          const std::vector<bool>& failed, const std::vector<size_t>& random_order,
                                          VerifyOrder order);

/// Second-largest and largest singular values of the centred points (m): the spread that
/// next_cube_to_verify maximises.
struct Spread {
  double width = 0.0;
  double length = 0.0;
};
Spread spread_of(const std::vector<Vector3>& points);

}  // namespace proxfusion::coordinator
