#pragma once
// camera_capture's DDS side: the `sim` source (RgbdFrame from the simulator), conversions
// between IDL messages and the core frame types, and the publisher of the four camera topics.
#include <atomic>
#include <memory>
#include <string>

#include "proxfusion/camera_capture/frame_source.h"
#include "proxfusion/common/geometry.h"
#include "proxfusion/transport/node.h"

namespace proxfusion::camera_capture {

/// The topics of one camera: rt/<camera_id>/color/image_raw, rt/<camera_id>/depth/image_raw,
/// rt/<camera_id>/color/camera_info, rt/<camera_id>/points, rt/<camera_id>/frame ("camera"
/// gives the names of proxfusion/topics.h).
struct CameraTopics {
  std::string color;
  std::string depth;
  std::string camera_info;
  std::string points;
  std::string frame;  ///< rt/<camera_id>/frame: PlainRgbdFrame
  static CameraTopics for_camera(const std::string& camera_id);
};

/// "<camera_id>_color_optical_frame".
std::string default_frame_id(const std::string& camera_id);
/// Empty when `camera_id` can name topics and frames (letters, digits, '_'; not starting with a
/// digit), else why not.
std::string validate_camera_id(const std::string& camera_id);

// ---- IDL <-> core ----

/// Empty when the frame is usable: images valid (validate_image), colour rgb8 or bgr8, depth
/// 16UC1 (or mono16), both of the camera_info's size, camera_info valid (positive focal
/// lengths, non-zero size). Else the reason, for the drop counter's log.
std::string check_rgbd_frame(const proxfusion_msgs::msg::RgbdFrame& frame);
/// Copies a frame that passed check_rgbd_frame into core types (bgr8 is reordered to R G B).
SourceFrame to_source_frame(const proxfusion_msgs::msg::RgbdFrame& frame);
Intrinsics to_intrinsics(const sensor_msgs::msg::CameraInfo& info, double depth_scale);

sensor_msgs::msg::CameraInfo to_camera_info(const Intrinsics& intrinsics, const std_msgs::msg::Header& header);
/// `image` CV_8UC3 (encoding "rgb8") or CV_16UC1 ("16UC1"); rows packed (step = width * bpp).
sensor_msgs::msg::Image to_image(const cv::Mat& image, const std::string& encoding,
                                 const std_msgs::msg::Header& header);
/// The organized XYZRGB cloud of an RGB-D frame: width x height points, FLOAT32 x y z and the
/// packed rgb (point_step 16), NaN where depth is missing, is_dense false.
/// Preconditions: validate(images, intrinsics) is empty.
sensor_msgs::msg::PointCloud2 to_point_cloud(const RgbdImage& images, const Intrinsics& intrinsics,
                                             const std_msgs::msg::Header& header);
/// A points-only frame (replayed PCD) in the same layout.
sensor_msgs::msg::PointCloud2 to_point_cloud(const PackedCloud& cloud_in, const std_msgs::msg::Header& header);

/// The extrinsics a plain frame carries: X_ParentCamera and where it came from
/// (DetectedObjectArray_Constants::EXTRINSICS_*; NONE: identity, no parent).
struct FrameExtrinsics {
  uint8_t source = 0;
  std::string parent;
  Isometry3 X_ParentCamera = Isometry3::Identity();
};
/// Fills `out` (a sample lent by the writer: every member the reader uses is written) from an
/// RGB-D frame. Empty when done, else why not (larger than 640 x 480, a frame id or parent frame
/// longer than 63 characters); `out` is then not to be published.
/// Preconditions: validate(frame.images, frame.intrinsics) is empty.
std::string fill_plain_frame(const SourceFrame& frame, const std::string& frame_id, const FrameExtrinsics& extrinsics,
                             proxfusion_msgs::msg::PlainRgbdFrame* out);

/// Source "sim": subscribes RgbdFrame on `topic` (qos sensor_large). Callbacks run on the node's
/// executor. A malformed frame is dropped and reported as "malformed/<topic>".
class SimSource : public FrameSource {
 public:
  SimSource(Node& node, std::string topic, size_t queue_depth);
  void start(Callbacks callbacks) override;
  void stop() override;
  std::string describe() const override { return "sim " + topic_; }

 private:
  Node& node_;
  std::string topic_;
  size_t queue_depth_;
  Subscription subscription_;
};

struct CaptureSettings {
  std::string camera_id = "camera";
  std::string frame_id;  ///< empty: default_frame_id(camera_id)
  bool publish_points = true;
  bool publish_plain_frames = true;
  /// Extrinsics copied into each plain frame (empty: not subscribed).
  std::string raw_extrinsics_topic = "rt/artag/extrinsics";
  std::string corrected_extrinsics_topic = "rt/calibration/extrinsics";
};

/// Publishes every frame of its source on the camera's topics with one stamp and frame id:
/// the plain frame (qos frames: data-sharing with readers on this host, filled in the writer's
/// lent sample), colour and depth (sensor_large), the organized cloud (sensor_large;
/// points-only frames publish only this), camera_info (latched: a late joiner gets the
/// intrinsics at once, and a reliable TRANSIENT_LOCAL writer also matches best-effort readers
/// such as ROS 2 tools'). Colour, depth and the cloud are built only while a reader is matched:
/// with perception on the plain frame, nothing pays for them unless an outside tool looks.
/// Frames that arrive while two are still waiting for the service thread are dropped and
/// counted as "dropped/source_frames" (the service is too slow for the device's rate).
class CameraCaptureAdapter {
 public:
  CameraCaptureAdapter(Node& node, const CaptureSettings& settings, std::unique_ptr<FrameSource> source);
  ~CameraCaptureAdapter();
  CameraCaptureAdapter(const CameraCaptureAdapter&) = delete;
  CameraCaptureAdapter& operator=(const CameraCaptureAdapter&) = delete;

  const CameraTopics& topics() const { return topics_; }
  const std::string& frame_id() const { return frame_id_; }
  /// Publishes one frame (runs on the executor thread).
  void publish(const SourceFrame& frame);

 private:
  void on_frame(SourceFrame&& frame);
  void on_drop(const std::string& counter, const std::string& reason);
  void on_extrinsics(const geometry_msgs::msg::TransformStamped& msg, bool corrected);
  void publish_plain_frame(const SourceFrame& frame);

  Node& node_;
  CaptureSettings settings_;
  CameraTopics topics_;
  std::string frame_id_;
  Publisher<sensor_msgs::msg::Image> color_pub_;
  Publisher<sensor_msgs::msg::Image> depth_pub_;
  Publisher<sensor_msgs::msg::CameraInfo> info_pub_;
  Publisher<sensor_msgs::msg::PointCloud2> points_pub_;
  Publisher<proxfusion_msgs::msg::PlainRgbdFrame> frame_pub_;
  Subscription raw_extrinsics_sub_, corrected_extrinsics_sub_;
  FrameExtrinsics raw_, corrected_;
  std::unique_ptr<FrameSource> source_;
  std::shared_ptr<std::atomic<int>> in_flight_ = std::make_shared<std::atomic<int>>(0);
};

}  // namespace proxfusion::camera_capture
