#pragma once
// artag_extrinsics' DDS side: colour image + camera_info + arm state in, the raw extrinsics
// X_BaseCamera (TransformStamped, latched) with its quality (latched) and the detections out.
#include <functional>
#include <optional>
#include <string>

#include "proxfusion/artag_extrinsics/extrinsics.h"
#include "proxfusion/transport/node.h"

namespace proxfusion::pb {
class ArtagExtrinsicsConfig;
}

namespace proxfusion::artag_extrinsics {

struct AdapterTopics {
  /// True: the colour image is the plain frame's on `frame` (PlainRgbdFrame); false: `image`.
  bool use_frames = false;
  std::string frame = "rt/camera/frame";
  std::string image = "rt/camera/color/image_raw";
  std::string camera_info = "rt/camera/color/camera_info";
  std::string arm_state = "rt/robot/arm/state";
  std::string extrinsics = "rt/artag/extrinsics";
  std::string quality = "rt/artag/extrinsics_quality";
  std::string detections = "rt/artag/detections";
  std::string base_frame_id = "base";
};

/// Estimator settings and topics of a config (angles converted to rad, stamps to ns).
EstimatorSettings estimator_settings(const pb::ArtagExtrinsicsConfig& config);
AdapterTopics adapter_topics(const pb::ArtagExtrinsicsConfig& config);

// ---- IDL -> core ----
/// Empty when usable: valid camera_info and a distortion model the pose can undo ("", "none",
/// "plumb_bob", "rational_polynomial"; any model with all-zero coefficients).
std::string check_camera_info(const sensor_msgs::msg::CameraInfo& info);
PinholeCamera to_camera(const sensor_msgs::msg::CameraInfo& info);
/// Empty when `image` is a valid rgb8, bgr8, rgba8, bgra8 or mono8 image.
std::string check_color_image(const sensor_msgs::msg::Image& image);
/// Grey view or conversion of an image that passed check_color_image.
cv::Mat to_gray(const sensor_msgs::msg::Image& image);
/// Grey conversion of the colour of a plain frame that passed msgs::validate_plain_frame.
cv::Mat to_gray(const proxfusion_msgs::msg::PlainRgbdFrame& frame);

/// Subscribes the image (sensor_large; or the plain frame, qos frames, with use_frames), camera_info
/// (latched) and arm state (state); publishes
/// TransformStamped (frame_id base_frame_id, child_frame_id the image's frame id) and
/// ExtrinsicsQuality, both latched (reliable, TRANSIENT_LOCAL: a late joiner gets the last
/// good value, which stays when later frames are unusable), and TagDetectionArray for every
/// processed image (sensor).
///
/// Bad input, each dropped and counted (the service carries on):
///   malformed/<image topic>        invalid image or unsupported encoding
///   malformed/<frame topic>        a plain frame that fails msgs::validate_plain_frame
///   malformed/<camera_info topic>  zero intrinsics, unknown distortion model
///   malformed/<arm state topic>    non-finite or non-unit wrist pose
///   images/no_camera_info          an image before any camera_info
///   images/size_mismatch           image size differs from camera_info's
/// and the estimator's own counters (extrinsics.h).
class ArtagExtrinsicsAdapter {
 public:
  ArtagExtrinsicsAdapter(Node& node, const EstimatorSettings& settings, const AdapterTopics& topics);

  const std::optional<ExtrinsicsEstimate>& estimate() const { return estimator_.estimate(); }

 private:
  void on_camera_info(const sensor_msgs::msg::CameraInfo& info);
  void on_image(const sensor_msgs::msg::Image& image);
  void on_frame(const proxfusion_msgs::msg::PlainRgbdFrame& frame, const SampleCheck& check);
  /// Both inputs end here: the size check against camera_info, detection, publication.
  void process(StampNs stamp, const std::string& frame_id, uint32_t width, uint32_t height,
               const std::function<cv::Mat()>& gray);
  void on_arm_state(const proxfusion_msgs::msg::ArmState& state);
  void publish_if_updated();

  Node& node_;
  AdapterTopics topics_;
  ExtrinsicsEstimator estimator_;
  std::optional<PinholeCamera> camera_;
  uint32_t camera_width_ = 0, camera_height_ = 0;
  std::string camera_frame_id_ = "camera_color_optical_frame";
  Publisher<geometry_msgs::msg::TransformStamped> extrinsics_pub_;
  Publisher<proxfusion_msgs::msg::ExtrinsicsQuality> quality_pub_;
  Publisher<proxfusion_msgs::msg::TagDetectionArray> detections_pub_;
  Subscription info_sub_, image_sub_, arm_sub_;
};

}  // namespace proxfusion::artag_extrinsics
