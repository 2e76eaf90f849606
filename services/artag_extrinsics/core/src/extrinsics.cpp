#include "proxfusion/artag_extrinsics/extrinsics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>

namespace proxfusion::artag_extrinsics {

namespace {

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<long>(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(), values.begin() + static_cast<long>(mid)));
}

struct Residuals {
  std::vector<double> translation;  // m
  std::vector<double> rotation;     // rad
};

Residuals residuals_to(const std::vector<FrameEstimate>& frames, const Isometry3& centre) {
  Residuals r;
  for (const FrameEstimate& f : frames) {
    const PoseDifference d = pose_difference(f.X_BaseCamera, centre);
    r.translation.push_back(d.translation);
    r.rotation.push_back(d.rotation);
  }
  return r;
}

// Indices within max(k * 1.4826 * MAD, floor) of the centre in both translation and rotation.
// 1.4826 * MAD estimates sigma for Gaussian residuals; the floor keeps a very tight window from
// rejecting frames for sub-millimetre differences.
std::vector<size_t> inliers_of(const Residuals& r, const WindowSettings& s) {
  const double t_limit = std::max(s.outlier_k * 1.4826 * median(r.translation), s.outlier_floor_translation_m);
  const double r_limit = std::max(s.outlier_k * 1.4826 * median(r.rotation), s.outlier_floor_rotation_rad);
  std::vector<size_t> inliers;
  for (size_t i = 0; i < r.translation.size(); ++i) {
    if (r.translation[i] <= t_limit && r.rotation[i] <= r_limit) inliers.push_back(i);
  }
  return inliers;
}

Isometry3 mean_of(const std::vector<FrameEstimate>& frames, const std::vector<size_t>& indices) {
  std::vector<Isometry3> poses;
  for (size_t i : indices) poses.push_back(frames[i].X_BaseCamera);
  return average_pose(poses);
}

// One camera pose for the corners of every frame in `indices` (see ExtrinsicsWindow). False when
// a frame lacks corners or the fit fails.
bool refine_jointly(const std::vector<FrameEstimate>& frames, const std::vector<size_t>& indices,
                    const Isometry3& initial, Isometry3* X_BaseCamera, double* rms_px) {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (size_t i : indices) {
    if (!(frames[i].focal_px > 0.0)) return false;
    for (size_t c = 0; c < 4; ++c) {
      const Vector3& p = frames[i].p_BaseCorners[c];
      object.emplace_back(p.x(), p.y(), p.z());
      image.emplace_back(frames[i].normalized[c].x(), frames[i].normalized[c].y());
    }
  }
  // Normalised coordinates: the camera matrix is the identity.
  const Isometry3 X_CameraBase0 = initial.inverse();
  cv::Mat R0(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R0.at<double>(r, c) = X_CameraBase0.linear()(r, c);
  }
  cv::Mat rvec, tvec = (cv::Mat_<double>(3, 1) << X_CameraBase0.translation().x(), X_CameraBase0.translation().y(),
                        X_CameraBase0.translation().z());
  cv::Rodrigues(R0, rvec);
  try {
    if (!cv::solvePnP(object, image, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec, true,
                      cv::SOLVEPNP_ITERATIVE)) {
      return false;
    }
  } catch (const cv::Exception&) {
    return false;
  }
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Isometry3 X_CameraBase = Isometry3::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X_CameraBase.linear()(r, c) = R.at<double>(r, c);
    X_CameraBase.translation()(r) = tvec.at<double>(r, 0);
  }
  if (!X_CameraBase.matrix().allFinite()) return false;
  double sum = 0.0;
  size_t k = 0;
  for (size_t i : indices) {
    for (size_t c = 0; c < 4; ++c, ++k) {
      const Vector3 p = X_CameraBase * frames[i].p_BaseCorners[c];
      if (!(p.z() > 0.0)) return false;
      const Eigen::Vector2d residual = p.head<2>() / p.z() - frames[i].normalized[c];
      sum += residual.squaredNorm() * frames[i].focal_px * frames[i].focal_px;
    }
  }
  *X_BaseCamera = X_CameraBase.inverse();
  *rms_px = std::sqrt(sum / static_cast<double>(k));
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------- window

void ExtrinsicsWindow::add(const FrameEstimate& frame) {
  frames_.push_back(frame);
  while (frames_.size() > settings_.size) frames_.pop_front();
}

ExtrinsicsWindow::Result ExtrinsicsWindow::estimate() const {
  Result result;
  if (frames_.size() < settings_.min_frames) return result;
  const std::vector<FrameEstimate> frames(frames_.begin(), frames_.end());

  // Robust centre: per-axis median translation; the medoid rotation (the frame's rotation with
  // the least summed angle to all others), which a minority of flipped poses cannot drag.
  Isometry3 centre = Isometry3::Identity();
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> v;
    for (const FrameEstimate& f : frames) v.push_back(f.X_BaseCamera.translation()[axis]);
    centre.translation()[axis] = median(v);
  }
  double best = std::numeric_limits<double>::infinity();
  for (const FrameEstimate& a : frames) {
    double sum = 0.0;
    for (const FrameEstimate& b : frames)
      sum += rotation_angle_between(a.X_BaseCamera.linear(), b.X_BaseCamera.linear());
    if (sum < best) {
      best = sum;
      centre.linear() = a.X_BaseCamera.linear();
    }
  }

  std::vector<size_t> inliers = inliers_of(residuals_to(frames, centre), settings_);
  if (inliers.empty()) return result;
  Isometry3 mean = mean_of(frames, inliers);
  inliers = inliers_of(residuals_to(frames, mean), settings_);  // once more around the mean
  if (inliers.size() < settings_.min_frames) return result;
  mean = mean_of(frames, inliers);

  ExtrinsicsEstimate& e = result.estimate;
  e.X_BaseCamera = mean;
  e.frames_used = inliers.size();
  e.frames_rejected = frames.size() - inliers.size();
  double t2 = 0.0, r2 = 0.0, reprojection = 0.0;
  for (size_t i : inliers) {
    const PoseDifference d = pose_difference(frames[i].X_BaseCamera, mean);
    t2 += d.translation * d.translation;
    r2 += d.rotation * d.rotation;
    reprojection += frames[i].reprojection_error_px;
    e.stamp = std::max(e.stamp, frames[i].stamp);
  }
  const double n = static_cast<double>(inliers.size());
  e.translation_spread_m = std::sqrt(t2 / n);
  e.rotation_spread_rad = std::sqrt(r2 / n);
  e.reprojection_error_px = reprojection / n;
  if (settings_.joint_refinement) {
    Isometry3 refined;
    double rms = 0.0;
    // A fit that lands far outside the inliers' spread has gone wrong (too little geometry):
    // keep the mean.
    const double t_bound = 3.0 * e.translation_spread_m + settings_.outlier_floor_translation_m;
    const double r_bound = 3.0 * e.rotation_spread_rad + settings_.outlier_floor_rotation_rad;
    if (refine_jointly(frames, inliers, mean, &refined, &rms)) {
      const PoseDifference d = pose_difference(refined, mean);
      if (d.translation <= t_bound && d.rotation <= r_bound) {
        e.X_BaseCamera = refined;
        e.reprojection_error_px = rms;
        e.jointly_refined = true;
      }
    }
  }
  const bool tight = e.translation_spread_m <= settings_.max_translation_spread_m &&
                     e.rotation_spread_rad <= settings_.max_rotation_spread_rad;
  result.status = !tight ? Status::kTooSpread
                  : (e.jointly_refined && e.reprojection_error_px > settings_.max_joint_reprojection_error_px)
                      ? Status::kInconsistent
                      : Status::kOk;
  return result;
}

// ---------------------------------------------------------------------------- wrist history

WristPoseHistory::Insert WristPoseHistory::insert(StampNs stamp, const Isometry3& X_BaseWrist) {
  if (!history_.empty() && stamp < history_.newest().stamp) {
    if (stamp < history_.newest().stamp - kNsPerSecond) {
      history_.clear();
      history_.insert(stamp, X_BaseWrist);
      return Insert::kTimeReset;
    }
    return Insert::kOutOfOrder;
  }
  history_.insert(stamp, X_BaseWrist);
  return Insert::kOk;
}

WristPoseHistory::Lookup WristPoseHistory::lookup(StampNs stamp, Isometry3* X_BaseWrist) const {
  if (history_.empty()) return Lookup::kMissing;
  if (stamp > history_.newest().stamp) return Lookup::kNotYet;
  const std::optional<Isometry3> pose = pose_at(history_, stamp, max_gap_ns_);
  if (!pose) return Lookup::kStale;
  *X_BaseWrist = *pose;
  return Lookup::kOk;
}

// ---------------------------------------------------------------------------- estimator

ExtrinsicsEstimator::ExtrinsicsEstimator(const EstimatorSettings& settings, Diagnostics& diagnostics)
    : settings_(settings),
      diagnostics_(diagnostics),
      detector_(settings.detector),
      wrist_(settings.arm_state_max_gap_ns),
      window_(settings.window) {}

std::vector<PosedDetection> ExtrinsicsEstimator::process_image(StampNs stamp, const cv::Mat& gray,
                                                               const PinholeCamera& camera) {
  std::vector<PosedDetection> detections;
  for (const TagDetection& d : detector_.detect(gray)) {
    PosedDetection posed;
    posed.detection = d;
    posed.pose_valid = estimate_tag_pose(d, camera, settings_.tag_size, &posed.pose);
    detections.push_back(posed);
  }
  if (detections.size() > 1) diagnostics_.count("tags/several_in_view");
  const PosedDetection* ours = nullptr;
  size_t matches = 0;
  for (const PosedDetection& d : detections) {
    if (d.detection.id == settings_.tag_id && d.detection.family == settings_.detector.family) {
      ours = &d;
      ++matches;
    }
  }
  // Each check below drops the frame (the last estimate stays) and counts why.
  if (matches == 0) {
    diagnostics_.count("tags/none_in_view");
    return detections;
  }
  if (matches > 1) {
    diagnostics_.count("tags/duplicate_id");
    return detections;
  }
  if (ours->detection.decision_margin < settings_.min_decision_margin) {
    diagnostics_.count("tags/low_margin");
    return detections;
  }
  if (!ours->pose_valid) {
    diagnostics_.count("tags/pose_failed");
    return detections;
  }
  if (ours->pose.view_angle > settings_.max_view_angle_rad) {
    // At grazing angles the corners crowd and the pose flips between its two minima.
    diagnostics_.count("tags/grazing_angle");
    return detections;
  }
  if (ours->pose.reprojection_error_px > settings_.max_reprojection_error_px) {
    diagnostics_.count("tags/bad_reprojection");
    return detections;
  }
  Observation observation{stamp, ours->pose.X_CameraTag, ours->pose.reprojection_error_px, {}, camera.fx};
  const auto corners = ideal_corners(ours->detection, camera);
  for (size_t i = 0; i < 4; ++i) {
    observation.normalized[i] =
        Eigen::Vector2d((corners[i].x() - camera.cx) / camera.fx, (corners[i].y() - camera.cy) / camera.fy);
  }
  Isometry3 X_BaseWrist;
  switch (wrist_.lookup(stamp, &X_BaseWrist)) {
    case WristPoseHistory::Lookup::kOk:
      use(observation, X_BaseWrist);
      break;
    case WristPoseHistory::Lookup::kMissing:
      diagnostics_.count("arm_state/missing");
      break;
    case WristPoseHistory::Lookup::kStale:
      diagnostics_.count("arm_state/stale");
      break;
    case WristPoseHistory::Lookup::kNotYet:
      // The state of this instant has not arrived yet: keep the observation (not the image).
      pending_.push_back(observation);
      while (pending_.size() > settings_.max_pending_observations) {
        pending_.pop_front();
        diagnostics_.count("arm_state/stale");
      }
      break;
  }
  return detections;
}

void ExtrinsicsEstimator::add_wrist_pose(StampNs stamp, const Isometry3& X_BaseWrist) {
  switch (wrist_.insert(stamp, X_BaseWrist)) {
    case WristPoseHistory::Insert::kOk:
      break;
    case WristPoseHistory::Insert::kOutOfOrder:
      diagnostics_.count("arm_state/out_of_order");
      return;
    case WristPoseHistory::Insert::kTimeReset:
      // Observations and window belong to the old clock's world.
      diagnostics_.count("arm_state/time_reset");
      diagnostics_.count("arm_state/stale", pending_.size());
      pending_.clear();
      window_.clear();
      return;
  }
  resolve_pending();
}

void ExtrinsicsEstimator::resolve_pending() {
  while (!pending_.empty() && pending_.front().stamp <= wrist_.newest()) {
    const Observation observation = pending_.front();
    pending_.pop_front();
    Isometry3 X_BaseWrist;
    if (wrist_.lookup(observation.stamp, &X_BaseWrist) == WristPoseHistory::Lookup::kOk) {
      use(observation, X_BaseWrist);
    } else {
      diagnostics_.count("arm_state/stale");
    }
  }
}

void ExtrinsicsEstimator::use(const Observation& observation, const Isometry3& X_BaseWrist) {
  FrameEstimate frame;
  frame.stamp = observation.stamp;
  frame.X_BaseCamera = camera_in_base(X_BaseWrist, settings_.X_WristTag, observation.X_CameraTag);
  frame.reprojection_error_px = observation.reprojection_error_px;
  const Isometry3 X_BaseTag = X_BaseWrist * settings_.X_WristTag;
  const auto model = tag_corners(settings_.tag_size);
  for (size_t i = 0; i < 4; ++i) frame.p_BaseCorners[i] = X_BaseTag * model[i];
  frame.normalized = observation.normalized;
  frame.focal_px = observation.focal_px;
  window_.add(frame);
  diagnostics_.count("frames/used");
  const ExtrinsicsWindow::Result result = window_.estimate();
  if (result.status == ExtrinsicsWindow::Status::kTooFewFrames) return;
  if (result.status == ExtrinsicsWindow::Status::kTooSpread) {
    diagnostics_.count("extrinsics/too_spread");
    return;
  }
  if (result.status == ExtrinsicsWindow::Status::kInconsistent) {
    diagnostics_.count("extrinsics/inconsistent");
    return;
  }
  diagnostics_.count("extrinsics/updates");
  estimate_ = result.estimate;
  updated_ = true;
}

bool ExtrinsicsEstimator::take_update() {
  const bool updated = updated_;
  updated_ = false;
  return updated;
}

}  // namespace proxfusion::artag_extrinsics
