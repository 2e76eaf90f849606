#pragma once
// From tag poses to the camera-to-robot transform:
//
//   X_BaseCamera = X_BaseWrist(t) * X_WristTag * inverse(X_CameraTag(t))
//
// with X_BaseWrist at the image's own stamp t (interpolated in the arm-state history, never the
// latest), the NOMINAL tag mounting X_WristTag the system is told, and X_CameraTag from the image.
// Per-frame estimates are averaged over a window with outlier rejection.
#include <array>
#include <cmath>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "proxfusion/artag_extrinsics/tag_pose.h"
#include "proxfusion/common/diagnostics.h"
#include "proxfusion/common/time.h"
#include "proxfusion/common/time_series.h"

namespace proxfusion::artag_extrinsics {

/// The transform of one frame.
inline Isometry3 camera_in_base(const Isometry3& X_BaseWrist, const Isometry3& X_WristTag,
                                const Isometry3& X_CameraTag) {
  return X_BaseWrist * X_WristTag * X_CameraTag.inverse();
}

struct WindowSettings {
  size_t size = 30;        ///< most recent accepted frames averaged
  size_t min_frames = 10;  ///< inliers needed before an estimate is given
  double outlier_k = 3.0;  ///< outlier beyond max(k * 1.4826 * MAD, floor) from the robust centre
  double outlier_floor_translation_m = 0.005;
  double outlier_floor_rotation_rad = 0.5 * M_PI / 180.0;
  /// Per-frame estimates spread wider than this (RMS of inliers to their mean) give no estimate.
  /// A sanity bound: a 6 cm tag at 1 m has 1-3 deg of rotation noise per frame, i.e. 2-5 cm
  /// of spread at the camera, which the joint refinement removes.
  double max_translation_spread_m = 0.10;
  double max_rotation_spread_rad = 6.0 * M_PI / 180.0;
  /// Refine the mean by one camera pose fitted to the corners of all inlier frames (below).
  bool joint_refinement = true;
  /// A joint fit reprojecting worse than this (RMS, px) gives no estimate: the frames disagree
  /// with one rigid camera (camera moved, kinematics or time misaligned).
  double max_joint_reprojection_error_px = 5.0;
};

struct FrameEstimate {
  StampNs stamp = 0;
  Isometry3 X_BaseCamera = Isometry3::Identity();
  double reprojection_error_px = 0.0;
  /// For the joint refinement: the tag's corners in base (through the wrist pose and the nominal
  /// mounting), where the image saw them as normalised coordinates ((u - cx) / fx, (v - cy) / fy,
  /// distortion removed), and fx to turn residuals back into pixels. focal_px 0: no corners.
  std::array<Vector3, 4> p_BaseCorners;
  std::array<Eigen::Vector2d, 4> normalized;
  double focal_px = 0.0;
};

struct ExtrinsicsEstimate {
  Isometry3 X_BaseCamera = Isometry3::Identity();
  StampNs stamp = 0;           ///< newest frame used
  size_t frames_used = 0;      ///< inliers
  size_t frames_rejected = 0;  ///< outliers dropped from the window
  /// RMS over the inliers' corners of the published pose (the joint fit), or the mean per-frame
  /// error without joint refinement.
  double reprojection_error_px = 0.0;
  bool jointly_refined = false;
  double translation_spread_m = 0.0;  ///< RMS distance of the inliers to the mean
  double rotation_spread_rad = 0.0;   ///< RMS angle of the inliers to the mean
};

/// Robust mean of the window: centre = per-axis median translation and the medoid rotation;
/// inliers within max(k * 1.4826 * MAD, floor) of it in both translation and rotation; their
/// mean (average_pose); then inliers and mean once more around that mean.
///
/// Joint refinement: the per-frame estimates are each limited by the small tag's rotation
/// noise, which the camera's distance multiplies (1 deg at 1 m is 1.7 cm). The corners of all
/// inlier frames, placed in base by their wrist poses, span a larger volume than one tag; one
/// camera pose fitted to all of them (Levenberg-Marquardt on the reprojection error, from the
/// mean) is the published estimate. It falls back to the mean if the fit fails or wanders off.
class ExtrinsicsWindow {
 public:
  explicit ExtrinsicsWindow(const WindowSettings& settings) : settings_(settings) {}
  void add(const FrameEstimate& frame);
  void clear() { frames_.clear(); }
  size_t size() const { return frames_.size(); }

  enum class Status { kOk, kTooFewFrames, kTooSpread, kInconsistent };
  struct Result {
    Status status = Status::kTooFewFrames;
    ExtrinsicsEstimate estimate;  ///< filled for kOk and kTooSpread
  };
  Result estimate() const;

 private:
  WindowSettings settings_;
  std::deque<FrameEstimate> frames_;
};

/// Wrist poses by stamp, for pairing an image with the wrist pose at its own stamp.
class WristPoseHistory {
 public:
  enum class Lookup { kOk, kMissing, kNotYet, kStale };
  /// `max_gap_ns`: states further apart around a stamp do not bracket it.
  WristPoseHistory(StampNs max_gap_ns, StampNs horizon_ns = 10 * kNsPerSecond)
      : max_gap_ns_(max_gap_ns), history_(horizon_ns) {}

  enum class Insert { kOk, kOutOfOrder, kTimeReset };
  /// Appends a state. An older stamp than the newest is dropped (kOutOfOrder), unless it is more
  /// than a second older: then the source's clock restarted (a simulator reset) and the history
  /// starts again from it (kTimeReset).
  Insert insert(StampNs stamp, const Isometry3& X_BaseWrist);
  /// kMissing: no state yet. kNotYet: `stamp` is newer than the newest state (it may still come).
  /// kStale: older than the history, or the states around it are more than max_gap apart.
  Lookup lookup(StampNs stamp, Isometry3* X_BaseWrist) const;
  bool empty() const { return history_.empty(); }
  StampNs newest() const { return history_.newest().stamp; }

 private:
  StampNs max_gap_ns_;
  TimeSeries<Isometry3> history_;
};

struct EstimatorSettings {
  DetectorSettings detector;
  int tag_id = 0;
  double tag_size = 0.06;                        ///< m, edge of the black square
  Isometry3 X_WristTag = Isometry3::Identity();  ///< NOMINAL mounting
  WindowSettings window;
  double max_view_angle_rad = 65.0 * M_PI / 180.0;
  double max_reprojection_error_px = 1.5;
  double min_decision_margin = 20.0;
  StampNs arm_state_max_gap_ns = 100'000'000;
  size_t max_pending_observations = 8;
};

/// A detection with its pose (when intrinsics and size allow one).
struct PosedDetection {
  TagDetection detection;
  bool pose_valid = false;
  TagPose pose;
};

/// The whole of artag_extrinsics without DDS: images and wrist poses in, extrinsics out.
///
/// Every image and state that cannot be used is counted on `diagnostics` (and nothing else
/// happens: the last estimate stays):
///   tags/none_in_view       no detection of tag_id (whatever else is seen)
///   tags/several_in_view    more than one tag detected (tag_id is still used if unique)
///   tags/duplicate_id       tag_id detected more than once: ambiguous, frame not used
///   tags/low_margin         decision margin below min_decision_margin
///   tags/pose_failed        no finite pose from the library
///   tags/grazing_angle      view angle above max_view_angle
///   tags/bad_reprojection   pose reprojects the corners worse than max_reprojection_error_px
///   arm_state/missing       no arm state received yet
///   arm_state/stale         no arm states bracketing the image stamp within max_gap (stopped,
///                           lagging beyond max_pending_observations, or too old)
///   arm_state/out_of_order  a state older than the newest one (dropped)
///   arm_state/time_reset    the arm's clock jumped back by more than a second (history restarted)
///   extrinsics/too_spread   the window's inliers spread wider than allowed: nothing published
///   extrinsics/inconsistent the joint fit reprojects worse than allowed: nothing published
///   extrinsics/updates      new estimates (outliers of each are in ExtrinsicsEstimate)
///   frames/used             frames whose estimate entered the window
class ExtrinsicsEstimator {
 public:
  ExtrinsicsEstimator(const EstimatorSettings& settings, Diagnostics& diagnostics);

  /// Detects and poses tags in `gray` (CV_8UC1), and adds the frame's X_BaseCamera to the window
  /// when the wrist pose at `stamp` is known (or keeps the observation until it is). Returns the
  /// detections for publication. `updated()` tells whether this produced a new estimate.
  std::vector<PosedDetection> process_image(StampNs stamp, const cv::Mat& gray, const PinholeCamera& camera);
  /// Adds a wrist state; resolves observations that were waiting for it.
  void add_wrist_pose(StampNs stamp, const Isometry3& X_BaseWrist);

  /// True once since the last call when the estimate changed.
  bool take_update();
  /// The last good estimate (kept when later frames are unusable).
  const std::optional<ExtrinsicsEstimate>& estimate() const { return estimate_; }
  const EstimatorSettings& settings() const { return settings_; }

 private:
  struct Observation {
    StampNs stamp = 0;
    Isometry3 X_CameraTag = Isometry3::Identity();
    double reprojection_error_px = 0.0;
    std::array<Eigen::Vector2d, 4> normalized;  // corners, normalised image coordinates
    double focal_px = 0.0;
  };
  void use(const Observation& observation, const Isometry3& X_BaseWrist);
  void resolve_pending();

  EstimatorSettings settings_;
  Diagnostics& diagnostics_;
  TagDetector detector_;
  WristPoseHistory wrist_;
  ExtrinsicsWindow window_;
  std::deque<Observation> pending_;
  std::optional<ExtrinsicsEstimate> estimate_;
  bool updated_ = false;
};

}  // namespace proxfusion::artag_extrinsics
