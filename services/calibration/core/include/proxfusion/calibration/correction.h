#pragma once
// The camera-to-robot correction of the paper's Algorithm 1 (calibrate_scene): pairs of an object
// centroid seen by the camera (camera frame) and the same centroid found by touch (base frame)
// give a rigid correction T of the base frame, so that T * X_BaseCamera_raw maps what the camera
// sees onto where the fingers found it:
//   fewer than three pairs: a translation (one pair) or the average of the translations (two);
//   three or more: the least-squares rigid transform (Kabsch/Umeyama by SVD, reflection-safe).
// Degenerate sets of three or more (coincident or collinear centroids leave the rotation unknown)
// fall back to the averaged translation and say so.
#include <string>
#include <vector>

#include "proxfusion/common/geometry.h"

namespace proxfusion::calibration {

struct CentroidPair {
  std::string object_id;
  Vector3 p_CameraObject = Vector3::Zero();  ///< vision centroid, camera optical frame
  Vector3 p_BaseObject = Vector3::Zero();    ///< touched centroid, base frame
};

enum class UpdateType { kNone = 0, kTranslation = 1, kAveragedTranslation = 2, kRigidTransformation = 3 };
const char* to_string(UpdateType type);

struct CorrectionOptions {
  double min_spread = 0.02;            ///< m; below it the pairs are coincident
  double collinear_tolerance = 0.004;  ///< m RMS from the best line; below it they are collinear
};

struct Correction {
  UpdateType type = UpdateType::kNone;
  Isometry3 T = Isometry3::Identity();  ///< base-frame correction: corrected = T * raw
  bool degenerate = false;
  std::string message;            ///< why, when degenerate
  std::vector<double> residuals;  ///< |T X_raw p_C - p_B| per pair (m)
  double rms_residual = 0.0;      ///< m
};

/// Computes the correction of `X_BaseCamera_raw` from the pairs.
Correction compute_correction(const std::vector<CentroidPair>& pairs, const Isometry3& X_BaseCamera_raw,
                              const CorrectionOptions& options = {});

/// Least-squares rigid transform T minimising sum |T a_i - b_i|^2 (no scale). Requires >= 3
/// points; with coplanar points the reflection that SVD may return is turned into a rotation.
Isometry3 fit_rigid_transform(const std::vector<Vector3>& a, const std::vector<Vector3>& b);

/// RMS distance of the points from their best-fitting line, and their largest distance from
/// their mean.
struct SpreadMeasures {
  double line_rms = 0.0;
  double spread = 0.0;
};
SpreadMeasures measure_spread(const std::vector<Vector3>& points);

}  // namespace proxfusion::calibration
