#pragma once
// The camera-to-robot correction of the paper's Algorithm 1 (calibrate_scene): pairs of an object
// centroid seen by the camera (camera frame) and the same centroid found by touch (base frame)
// give a rigid correction T of the base frame, so that T * X_BaseCamera_raw maps what the camera
// sees onto where the fingers found it:
//   fewer than three pairs: a translation (one pair) or the average of the translations (two);
//   three or more: the least-squares rigid transform (Kabsch/Umeyama by SVD, reflection-safe);
//   from `camera_scale_min_pairs` pairs on (beyond the paper, off by default), that transform
//   together with a common scale m of the camera-frame x and y, the correction of a focal length
//   that the published intrinsics have wrong: p_Base = T * X_BaseCamera_raw * diag(m, m, 1) * p_C.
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

enum class UpdateType {
  kNone = 0,
  kTranslation = 1,
  kAveragedTranslation = 2,
  kRigidTransformation = 3,
  kRigidAndCameraScale = 4,
};
const char* to_string(UpdateType type);

struct CorrectionOptions {
  double min_spread = 0.02;            ///< m; below it the pairs are coincident
  double collinear_tolerance = 0.004;  ///< m RMS from the best line; below it they are collinear
  /// From this many pairs on, the camera scale is fitted with the rigid transform; 0: never.
  uint32_t camera_scale_min_pairs = 0;
  /// The scale's prior: m ~ N(1, sigma). A Kinect-class camera's published focal length is
  /// within about 2 % of its calibrated one (see the README's reality gap).
  double camera_scale_sigma = 0.02;
  /// m; the standard deviation, per axis, of a pair's vision-to-touch difference after the right
  /// correction (vision and touch noise together). It weighs the pairs against the prior.
  double pair_sigma = 0.002;
  /// The scale is searched within 1 +- this.
  double max_camera_scale_change = 0.1;
};

struct Correction {
  UpdateType type = UpdateType::kNone;
  Isometry3 T = Isometry3::Identity();  ///< base-frame correction: corrected = T * raw
  /// Multiplies a camera-frame point's x and y before the corrected extrinsics (1: none). It is
  /// published intrinsics' fx / true fx: a camera that overstates its focal length by 1 % makes
  /// the scene 1 % narrower than it is.
  double camera_xy_scale = 1.0;
  bool degenerate = false;
  std::string message;            ///< why, when degenerate
  std::vector<double> residuals;  ///< |T X_raw diag(m, m, 1) p_C - p_B| per pair (m)
  double rms_residual = 0.0;      ///< m
};

/// Computes the correction of `X_BaseCamera_raw` from the pairs.
Correction compute_correction(const std::vector<CentroidPair>& pairs, const Isometry3& X_BaseCamera_raw,
                              const CorrectionOptions& options = {});

/// Least-squares rigid transform T minimising sum |T a_i - b_i|^2 (no scale). Requires >= 3
/// points; with coplanar points the reflection that SVD may return is turned into a rotation.
Isometry3 fit_rigid_transform(const std::vector<Vector3>& a, const std::vector<Vector3>& b);

/// The rigid transform and camera scale minimising
///   sum |T X_BaseCamera_raw diag(m, m, 1) a_i - b_i|^2 / pair_sigma^2 + ((m - 1) / camera_scale_sigma)^2
/// (a MAP estimate: the pairs' Gaussian noise and the scale's prior), with a the camera-frame and b
/// the base-frame points (>= 3). For each m the best T is Kabsch's; m is searched on a grid over
/// 1 +- max_camera_scale_change and then refined by golden section.
struct ScaledFit {
  Isometry3 T = Isometry3::Identity();
  double camera_xy_scale = 1.0;
};
ScaledFit fit_rigid_and_camera_scale(const std::vector<Vector3>& p_Camera, const std::vector<Vector3>& p_Base,
                                     const Isometry3& X_BaseCamera_raw, const CorrectionOptions& options);

/// A camera-frame point with its x and y multiplied by `scale`.
inline Vector3 scale_camera_xy(const Vector3& p_Camera, double scale) {
  return {scale * p_Camera.x(), scale * p_Camera.y(), p_Camera.z()};
}

/// RMS distance of the points from their best-fitting line, and their largest distance from
/// their mean.
struct SpreadMeasures {
  double line_rms = 0.0;
  double spread = 0.0;
};
SpreadMeasures measure_spread(const std::vector<Vector3>& points);

}  // namespace proxfusion::calibration
