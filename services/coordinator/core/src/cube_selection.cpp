#include "proxfusion/coordinator/cube_selection.h"

#include <Eigen/SVD>

namespace proxfusion::coordinator {

Spread spread_of(const std::vector<Vector3>& points) {
  if (points.size() < 2) return {};
  Vector3 mean = Vector3::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::MatrixXd centred(points.size(), 3);
  for (size_t i = 0; i < points.size(); ++i) centred.row(static_cast<Eigen::Index>(i)) = (points[i] - mean).transpose();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred);
  // min(n, 3) values, descending: two for two points. Copying them into a Vector3 read past the
  // end (AddressSanitizer, tools/sanitize.sh).
  const Eigen::VectorXd s = svd.singularValues();
  return {s(1), s(0)};
}

std::optional<size_t> next_cube_to_verify(const std::vector<Vector3>& positions, const std::vector<bool>& verified,
                                          const std::vector<bool>& failed, const std::vector<size_t>& random_order,
                                          VerifyOrder order) {
  const auto marked = [](const std::vector<bool>& mask, size_t i) { return i < mask.size() && mask[i]; };
  const auto available = [&](size_t i) { return i < positions.size() && !marked(verified, i) && !marked(failed, i); };
  std::vector<Vector3> set;
  for (size_t i = 0; i < positions.size(); ++i) {
    if (marked(verified, i)) set.push_back(positions[i]);
  }
  if (order == VerifyOrder::kRandom || set.empty()) {
    for (size_t i : random_order) {
      if (available(i)) return i;
    }
    return std::nullopt;
  }
  set.push_back(Vector3::Zero());  // the candidate's place
  std::optional<size_t> best;
  double best_width = -1.0, best_length = -1.0;
  // Widths within 1 mm count as equal (noise of the estimates), so that the length decides then.
  constexpr double kTie = 0.001;
  for (size_t i : random_order) {
    if (!available(i)) continue;
    set.back() = positions[i];
    const Spread s = spread_of(set);
    if (!best || s.width > best_width + kTie || (s.width > best_width - kTie && s.length > best_length)) {
      best = i;
      best_width = s.width;
      best_length = s.length;
    }
  }
  return best;
}

}  // namespace proxfusion::coordinator
