#include "proxfusion/artag_extrinsics/testing/cases.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

namespace proxfusion::artag_extrinsics::testing {

TagPoseError evaluate_tag_pose(const TagPoseCase& c, TagDetector& detector) {
  TagPoseError error;
  cv::Mat gray;
  cv::cvtColor(c.color, gray, cv::COLOR_RGB2GRAY);
  const TagDetection* found = nullptr;
  const std::vector<TagDetection> detections = detector.detect(gray);
  for (const TagDetection& d : detections) {
    if (d.id == c.tag.id && d.family == c.tag.family) found = &d;
  }
  if (!found) return error;
  TagPose pose;
  if (!estimate_tag_pose(*found, c.camera, c.tag.tag_size, &pose)) return error;
  error.found = true;
  const PoseDifference d = pose_difference(pose.X_CameraTag, c.X_CameraTag_true);
  error.translation_m = d.translation;
  error.angle_rad = d.rotation;
  error.reprojection_px = pose.reprojection_error_px;
  error.view_angle_rad = pose.view_angle;
  const auto truth = true_corners(c.tag, c.X_CameraTag_true, c.camera);
  const auto corners = ideal_corners(*found, c.camera);
  for (size_t i = 0; i < 4; ++i)
    error.max_corner_error_px = std::max(error.max_corner_error_px, (corners[i] - truth[i]).norm());
  return error;
}

std::vector<TagPoseCase> synthetic_tag_pose_cases(double distance, double max_tilt_rad, int count, uint32_t seed,
                                                  const TagTarget& tag, const RenderOptions& options,
                                                  const PinholeCamera& camera) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<TagPoseCase> cases;
  // Facing the camera: tag +z towards the camera (-z optical), tag +y up (-y optical).
  const Eigen::Matrix3d facing = Eigen::AngleAxisd(M_PI, Vector3::UnitX()).toRotationMatrix();
  for (int i = 0; i < count; ++i) {
    TagPoseCase c;
    c.name = "synthetic_" + std::to_string(static_cast<int>(distance * 100)) + "cm_" + std::to_string(i);
    c.camera = camera;
    c.tag = tag;
    // Within the middle of the image: |x|, |y| up to ~35 % of the half field of view.
    const double z = distance * (1.0 + 0.05 * unit(rng));
    const double x = 0.35 * unit(rng) * z * (options.width / 2.0) / camera.fx;
    const double y = 0.35 * unit(rng) * z * (options.height / 2.0) / camera.fy;
    const double tilt = max_tilt_rad * std::abs(unit(rng));
    const double tilt_axis = M_PI * unit(rng);
    const double roll = M_PI * unit(rng);
    const Vector3 axis(std::cos(tilt_axis), std::sin(tilt_axis), 0.0);  // in the tag plane
    Isometry3 X = Isometry3::Identity();
    X.linear() = facing * Eigen::AngleAxisd(tilt, axis).toRotationMatrix() *
                 Eigen::AngleAxisd(roll, Vector3::UnitZ()).toRotationMatrix();
    X.translation() = Vector3(x, y, z);
    c.X_CameraTag_true = X;
    RenderOptions o = options;
    o.seed = seed * 1000u + static_cast<uint32_t>(i);
    c.color = render_tag(tag, X, camera, o);
    cases.push_back(std::move(c));
  }
  return cases;
}

Isometry3 default_nominal_mounting() { return make_pose_rpy(Vector3(0.0, 0.045, -0.04), -M_PI / 2.0, 0.0, 0.0); }

namespace {

// The tool (= wrist here) pointing down with the closing axis at `yaw` from base +x.
Isometry3 wrist_pointing_down(const Vector3& p, double yaw) {
  Isometry3 X = Isometry3::Identity();
  const Vector3 x(std::cos(yaw), std::sin(yaw), 0.0);
  const Vector3 z(0.0, 0.0, -1.0);
  X.linear().col(0) = x;
  X.linear().col(1) = z.cross(x);
  X.linear().col(2) = z;
  X.translation() = p;
  return X;
}

}  // namespace

ExtrinsicsCase synthetic_extrinsics_case(const std::string& name, const Isometry3& X_WristTag_true,
                                         const Isometry3& X_WristTag_nominal, int frame_count, uint32_t seed,
                                         const RenderOptions& options) {
  ExtrinsicsCase c;
  c.name = name;
  c.X_WristTag_true = X_WristTag_true;
  c.X_WristTag_nominal = X_WristTag_nominal;
  // Camera on the tag side (-y of base when the tool points down at yaw 0), ~1 m away, looking
  // slightly down at the work area.
  c.X_BaseCamera_true = look_at(Vector3(0.65, -0.95, 0.62), Vector3(0.6, 0.0, 0.38));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const StampNs start = 1'000 * kNsPerSecond;
  for (int i = 0; i < frame_count; ++i) {
    ExtrinsicsFrame f;
    f.stamp = start + static_cast<StampNs>(i) * kNsPerSecond / 30;
    f.X_BaseWrist =
        wrist_pointing_down(Vector3(0.6 + 0.05 * unit(rng), 0.0 + 0.05 * unit(rng), 0.40 + 0.04 * unit(rng)),
                            (15.0 * M_PI / 180.0) * unit(rng));
    const Isometry3 X_CameraTag = c.X_BaseCamera_true.inverse() * f.X_BaseWrist * X_WristTag_true;
    RenderOptions o = options;
    o.seed = seed * 1000u + static_cast<uint32_t>(i);
    f.color = render_tag(c.tag, X_CameraTag, c.camera, o);
    c.frames.push_back(std::move(f));
  }
  return c;
}

Isometry3 predicted_extrinsics(const ExtrinsicsCase& c, const WindowSettings& window) {
  WindowSettings s = window;
  s.size = c.frames.size();
  s.min_frames = 1;
  s.outlier_floor_translation_m = 1e9;
  s.outlier_floor_rotation_rad = 1e9;
  s.max_translation_spread_m = 1e9;
  s.max_rotation_spread_rad = 1e9;
  ExtrinsicsWindow w(s);
  const auto model = tag_corners(c.tag.tag_size);
  for (const ExtrinsicsFrame& f : c.frames) {
    const Isometry3 X_CameraTag = c.X_BaseCamera_true.inverse() * f.X_BaseWrist * c.X_WristTag_true;
    FrameEstimate e;
    e.stamp = f.stamp;
    e.X_BaseCamera = camera_in_base(f.X_BaseWrist, c.X_WristTag_nominal, X_CameraTag);
    const Isometry3 X_BaseTag_nominal = f.X_BaseWrist * c.X_WristTag_nominal;
    for (size_t i = 0; i < 4; ++i) {
      e.p_BaseCorners[i] = X_BaseTag_nominal * model[i];
      const Vector3 p = X_CameraTag * model[i];  // where the tag really is
      e.normalized[i] = p.head<2>() / p.z();
    }
    e.focal_px = c.camera.fx;
    w.add(e);
  }
  return w.estimate().estimate.X_BaseCamera;
}

ExtrinsicsOutcome run_extrinsics_case(const ExtrinsicsCase& c, EstimatorSettings settings, Diagnostics& diagnostics) {
  settings.tag_id = c.tag.id;
  settings.tag_size = c.tag.tag_size;
  settings.detector.family = c.tag.family;
  settings.X_WristTag = c.X_WristTag_nominal;
  ExtrinsicsEstimator estimator(settings, diagnostics);
  const StampNs hold = 5'000'000;  // 5 ms either side: a 100 Hz arm stream
  for (const ExtrinsicsFrame& f : c.frames) {
    estimator.add_wrist_pose(f.stamp - hold, f.X_BaseWrist);
    estimator.add_wrist_pose(f.stamp + hold, f.X_BaseWrist);
    cv::Mat gray;
    cv::cvtColor(f.color, gray, cv::COLOR_RGB2GRAY);
    estimator.process_image(f.stamp, gray, c.camera);
  }
  ExtrinsicsOutcome outcome;
  outcome.estimate = estimator.estimate();
  outcome.predicted = predicted_extrinsics(c, settings.window);
  if (outcome.estimate) {
    outcome.error_to_truth = pose_difference(outcome.estimate->X_BaseCamera, c.X_BaseCamera_true);
    outcome.error_to_predicted = pose_difference(outcome.estimate->X_BaseCamera, outcome.predicted);
  }
  return outcome;
}

}  // namespace proxfusion::artag_extrinsics::testing
