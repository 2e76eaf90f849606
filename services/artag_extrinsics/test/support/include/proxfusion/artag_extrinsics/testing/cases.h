#pragma once
// Known-truth cases for the tag pose and the extrinsics, and the functions that score the
// service's core on them. The cases are synthesized here (tag_render.h); a simulator-based
// variant only has to fill the same structs from `proxfusion sim-render` output (colour image,
// camera_info.json, the true camera pose and tag mounting of ground_truth.json) and call the
// same evaluate/run functions.
#include <optional>
#include <string>
#include <vector>

#include "proxfusion/artag_extrinsics/extrinsics.h"
#include "proxfusion/artag_extrinsics/testing/tag_render.h"

namespace proxfusion::artag_extrinsics::testing {

/// One image with the true pose of the tag in it.
struct TagPoseCase {
  std::string name;
  cv::Mat color;  ///< RGB
  PinholeCamera camera;
  TagTarget tag;
  Isometry3 X_CameraTag_true = Isometry3::Identity();
};

struct TagPoseError {
  bool found = false;
  double translation_m = 0.0;
  double angle_rad = 0.0;
  double reprojection_px = 0.0;
  double view_angle_rad = 0.0;
  double max_corner_error_px = 0.0;  ///< detected (ROS convention) vs true corners
};

/// Detects the case's tag (its id, the only one of that id) and compares its pose with the truth.
TagPoseError evaluate_tag_pose(const TagPoseCase& c, TagDetector& detector);

/// `count` views of the tag at about `distance` m: lateral offsets within the image, tilts up to
/// `max_tilt_rad` away from facing the camera, any roll about the tag normal; each image with
/// its own noise seed.
std::vector<TagPoseCase> synthetic_tag_pose_cases(double distance, double max_tilt_rad, int count, uint32_t seed,
                                                  const TagTarget& tag = {}, const RenderOptions& options = {},
                                                  const PinholeCamera& camera = {});

struct ExtrinsicsFrame {
  StampNs stamp = 0;
  cv::Mat color;  ///< RGB
  Isometry3 X_BaseWrist = Isometry3::Identity();
};

/// Frames of the wrist tag seen by a fixed camera; the tag is where X_WristTag_true puts it, and
/// the estimator is told X_WristTag_nominal.
struct ExtrinsicsCase {
  std::string name;
  PinholeCamera camera;
  TagTarget tag;
  Isometry3 X_BaseCamera_true = Isometry3::Identity();
  Isometry3 X_WristTag_true = Isometry3::Identity();
  Isometry3 X_WristTag_nominal = Isometry3::Identity();
  std::vector<ExtrinsicsFrame> frames;
};

/// The project's default scene: camera ~1 m from the wrist on its tag side, the tool pointing
/// down, wrist poses spread a few cm and ±15° of yaw; frames 1/30 s apart from `start`.
ExtrinsicsCase synthetic_extrinsics_case(const std::string& name, const Isometry3& X_WristTag_true,
                                         const Isometry3& X_WristTag_nominal, int frame_count, uint32_t seed,
                                         const RenderOptions& options = {});
/// The nominal mounting of the shipped config: tag on the wrist's +y side, 4.5 cm out and 4 cm
/// up from the wrist origin, upright when the tool points down.
Isometry3 default_nominal_mounting();

struct ExtrinsicsOutcome {
  std::optional<ExtrinsicsEstimate> estimate;
  PoseDifference error_to_truth;                ///< estimate vs X_BaseCamera_true
  Isometry3 predicted = Isometry3::Identity();  ///< what the mounting error alone makes of it
  PoseDifference error_to_predicted;            ///< estimate vs predicted
};

/// Where the mounting error alone sends the estimate: the window (all frames, no outlier
/// rejection, `window`'s joint refinement) on noise-free observations — the true corners
/// projected exactly, explained with the nominal mounting. Equals X_BaseCamera_true when the
/// mounting is nominal.
Isometry3 predicted_extrinsics(const ExtrinsicsCase& c, const WindowSettings& window = {});

/// Feeds the case to an ExtrinsicsEstimator: arm states at 100 Hz covering every frame (each
/// frame's wrist pose held from 5 ms before to 5 ms after it), then the frame's image.
ExtrinsicsOutcome run_extrinsics_case(const ExtrinsicsCase& c, EstimatorSettings settings, Diagnostics& diagnostics);

}  // namespace proxfusion::artag_extrinsics::testing
