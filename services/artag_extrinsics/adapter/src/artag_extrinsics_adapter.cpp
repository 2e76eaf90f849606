#include "proxfusion/artag_extrinsics/artag_extrinsics_adapter.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "artag_extrinsics.pb.h"
#include "proxfusion/common/log.h"
#include "proxfusion/common/proto_geometry.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/msgs/plain_frame.h"
#include "proxfusion/msgs/validate.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::artag_extrinsics {

namespace {

constexpr double kDeg = M_PI / 180.0;

bool all_zero(const std::vector<double>& d) {
  for (double v : d) {
    if (v != 0.0) return false;
  }
  return true;
}

}  // namespace

EstimatorSettings estimator_settings(const pb::ArtagExtrinsicsConfig& config) {
  EstimatorSettings s;
  const auto& d = config.detector();
  s.detector.family = d.family();
  s.detector.quad_decimate = d.quad_decimate();
  s.detector.quad_sigma = d.quad_sigma();
  s.detector.refine_edges = d.refine_edges();
  s.detector.decode_sharpening = d.decode_sharpening();
  s.detector.max_hamming = static_cast<int>(d.max_hamming());
  s.detector.threads = static_cast<int>(d.threads());
  s.tag_id = config.tag_id();
  s.tag_size = config.tag_size();
  s.X_WristTag = to_eigen(config.wrist_to_tag());
  const auto& w = config.window();
  s.window.size = w.size();
  s.window.min_frames = w.min_frames();
  s.window.outlier_k = w.outlier_k();
  s.window.outlier_floor_translation_m = w.outlier_floor_translation_m();
  s.window.outlier_floor_rotation_rad = w.outlier_floor_rotation_deg() * kDeg;
  s.window.max_translation_spread_m = w.max_translation_spread_m();
  s.window.max_rotation_spread_rad = w.max_rotation_spread_deg() * kDeg;
  s.window.joint_refinement = w.joint_refinement();
  s.window.max_joint_reprojection_error_px = w.max_joint_reprojection_error_px();
  s.max_view_angle_rad = config.max_view_angle_deg() * kDeg;
  s.max_reprojection_error_px = config.max_reprojection_error_px();
  s.min_decision_margin = config.min_decision_margin();
  s.arm_state_max_gap_ns = from_seconds(config.arm_state_max_gap_s());
  s.max_pending_observations = config.max_pending_observations();
  return s;
}

AdapterTopics adapter_topics(const pb::ArtagExtrinsicsConfig& config) {
  AdapterTopics t;
  t.use_frames = config.image_input() == pb::ArtagExtrinsicsConfig::FRAMES;
  t.frame = config.frame_topic();
  t.image = config.image_topic();
  t.camera_info = config.camera_info_topic();
  t.arm_state = config.arm_state_topic();
  t.extrinsics = config.extrinsics_topic();
  t.quality = config.quality_topic();
  t.detections = config.detections_topic();
  t.base_frame_id = config.base_frame_id();
  return t;
}

std::string check_camera_info(const sensor_msgs::msg::CameraInfo& info) {
  const std::string problem = msgs::validate_camera_info(info);
  if (!problem.empty()) return problem;
  const std::string& model = info.distortion_model();
  if (model.empty() || model == "none" || model == "plumb_bob" || model == "rational_polynomial" ||
      all_zero(info.d())) {
    for (double v : info.d()) {
      if (!std::isfinite(v)) return "non-finite distortion coefficient";
    }
    return {};
  }
  return "distortion model '" + model + "' is not supported";
}

PinholeCamera to_camera(const sensor_msgs::msg::CameraInfo& info) {
  PinholeCamera camera;
  camera.fx = info.k()[0];
  camera.cx = info.k()[2];
  camera.fy = info.k()[4];
  camera.cy = info.k()[5];
  if (!all_zero(info.d())) camera.distortion = info.d();
  return camera;
}

std::string check_color_image(const sensor_msgs::msg::Image& image) {
  const std::string problem = msgs::validate_image(image);
  if (!problem.empty()) return problem;
  const std::string& e = image.encoding();
  if (e != "rgb8" && e != "bgr8" && e != "rgba8" && e != "bgra8" && e != "mono8") {
    return "encoding '" + e + "' is not a colour or grey 8-bit image";
  }
  return {};
}

cv::Mat to_gray(const sensor_msgs::msg::Image& image) {
  const std::string& e = image.encoding();
  const int type = e == "mono8" ? CV_8UC1 : (e == "rgba8" || e == "bgra8") ? CV_8UC4 : CV_8UC3;
  const cv::Mat view(static_cast<int>(image.height()), static_cast<int>(image.width()), type,
                     const_cast<uint8_t*>(image.data().data()), image.step());
  cv::Mat gray;
  if (e == "mono8") return view;  // read in place while the message lives
  if (e == "rgb8") cv::cvtColor(view, gray, cv::COLOR_RGB2GRAY);
  if (e == "bgr8") cv::cvtColor(view, gray, cv::COLOR_BGR2GRAY);
  if (e == "rgba8") cv::cvtColor(view, gray, cv::COLOR_RGBA2GRAY);
  if (e == "bgra8") cv::cvtColor(view, gray, cv::COLOR_BGRA2GRAY);
  return gray;
}

cv::Mat to_gray(const proxfusion_msgs::msg::PlainRgbdFrame& frame) {
  const cv::Mat view(static_cast<int>(frame.height()), static_cast<int>(frame.width()), CV_8UC3,
                     const_cast<uint8_t*>(frame.color().data()));
  cv::Mat gray;
  cv::cvtColor(view, gray, cv::COLOR_RGB2GRAY);
  return gray;
}

ArtagExtrinsicsAdapter::ArtagExtrinsicsAdapter(Node& node, const EstimatorSettings& settings,
                                               const AdapterTopics& topics)
    : node_(node), topics_(topics), estimator_(settings, node.diagnostics()) {
  extrinsics_pub_ = node_.advertise<geometry_msgs::msg::TransformStamped>(topics_.extrinsics, qos::kLatched);
  quality_pub_ = node_.advertise<proxfusion_msgs::msg::ExtrinsicsQuality>(topics_.quality, qos::kLatched);
  detections_pub_ = node_.advertise<proxfusion_msgs::msg::TagDetectionArray>(topics_.detections, qos::kSensor);
  info_sub_ = node_.subscribe<sensor_msgs::msg::CameraInfo>(
      topics_.camera_info, qos::kLatched, [this](const sensor_msgs::msg::CameraInfo& m) { on_camera_info(m); });
  // Two images at most wait for the detector: a slow frame makes the service skip to the newest.
  if (topics_.use_frames) {
    // Read in place (data-sharing on this host): the grey image is made straight from the
    // writer's pool.
    image_sub_ = node_.subscribe_in_place<proxfusion_msgs::msg::PlainRgbdFrame>(
        topics_.frame, qos::kFrames,
        [this](const proxfusion_msgs::msg::PlainRgbdFrame& m, const SampleCheck& check) { on_frame(m, check); },
        SubscribeOptions{2});
  } else {
    image_sub_ = node_.subscribe<sensor_msgs::msg::Image>(
        topics_.image, qos::kSensorLarge, [this](const sensor_msgs::msg::Image& m) { on_image(m); },
        SubscribeOptions{2});
  }
  // Arm states at ~100 Hz: keep every one (the pairing interpolates between them).
  arm_sub_ = node_.subscribe<proxfusion_msgs::msg::ArmState>(
      topics_.arm_state, qos::kState, [this](const proxfusion_msgs::msg::ArmState& m) { on_arm_state(m); },
      SubscribeOptions{512});
  node_.diagnostics().set_health(Health::kWarn, "no extrinsics yet (waiting for the wrist tag)");
  PF_LOG(Info) << "tag " << settings.detector.family << " id " << settings.tag_id << ", " << settings.tag_size
               << " m; images " << (topics_.use_frames ? topics_.frame : topics_.image) << ", arm " << topics_.arm_state
               << " -> " << topics_.extrinsics;
}

void ArtagExtrinsicsAdapter::on_camera_info(const sensor_msgs::msg::CameraInfo& info) {
  const std::string problem = check_camera_info(info);
  if (!problem.empty()) {
    // Dropped: the previous intrinsics (if any) stay in use.
    node_.diagnostics().count("malformed/" + topics_.camera_info);
    PF_LOG_THROTTLED(Warn, 5.0) << "dropped camera_info: " << problem;
    return;
  }
  camera_ = to_camera(info);
  camera_width_ = info.width();
  camera_height_ = info.height();
}

void ArtagExtrinsicsAdapter::on_image(const sensor_msgs::msg::Image& image) {
  const std::string problem = check_color_image(image);
  if (!problem.empty()) {
    node_.diagnostics().count("malformed/" + topics_.image);
    PF_LOG_THROTTLED(Warn, 5.0) << "dropped an image: " << problem;
    return;
  }
  process(msgs::to_stamp(image.header().stamp()), image.header().frame_id(), image.width(), image.height(),
          [&] { return to_gray(image); });
}

void ArtagExtrinsicsAdapter::on_frame(const proxfusion_msgs::msg::PlainRgbdFrame& frame, const SampleCheck& check) {
  const std::string problem = msgs::validate_plain_frame(frame);
  // Read out of the sample first (it may be the writer's memory), then checked: a frame that
  // camera_capture overwrote meanwhile is dropped and counted, and the next one is used.
  const StampNs stamp = msgs::stamp_of(frame);
  const std::string frame_id = msgs::text_of(frame.frame_id());
  const uint32_t width = frame.width(), height = frame.height();
  // The grey image only for a frame process() will use (not before the first camera_info, nor
  // of another size): it is the one thing here that costs (a colour conversion of the image).
  cv::Mat gray;
  if (problem.empty() && camera_ && width == camera_width_ && height == camera_height_) gray = to_gray(frame);
  if (!check.intact()) {
    node_.diagnostics().count("images/torn");
    PF_LOG_THROTTLED(Warn, 5.0) << "dropped a frame that camera_capture overwrote while it waited here";
    return;
  }
  if (!problem.empty()) {
    node_.diagnostics().count("malformed/" + topics_.frame);
    PF_LOG_THROTTLED(Warn, 5.0) << "dropped a frame: " << problem;
    return;
  }
  process(stamp, frame_id, width, height, [&] { return gray; });
}

void ArtagExtrinsicsAdapter::process(StampNs stamp, const std::string& frame_id, uint32_t width, uint32_t height,
                                     const std::function<cv::Mat()>& gray) {
  if (!camera_) {
    node_.diagnostics().count("images/no_camera_info");
    PF_LOG_THROTTLED(Info, 5.0) << "image before any camera_info on " << topics_.camera_info << ": skipped";
    return;
  }
  if (width != camera_width_ || height != camera_height_) {
    node_.diagnostics().count("images/size_mismatch");
    PF_LOG_THROTTLED(Warn, 5.0) << "image " << width << "x" << height << " but camera_info " << camera_width_ << "x"
                                << camera_height_ << ": skipped";
    return;
  }
  camera_frame_id_ = frame_id.empty() ? camera_frame_id_ : frame_id;
  const std::vector<PosedDetection> detections = estimator_.process_image(stamp, gray(), *camera_);
  publish_if_updated();
  if (detections_pub_.matched_subscribers() == 0) return;  // a debug output: built only when wanted

  proxfusion_msgs::msg::TagDetectionArray array;
  array.header(msgs::make_header(stamp, camera_frame_id_));
  for (const PosedDetection& d : detections) {
    proxfusion_msgs::msg::TagDetection msg;
    msg.id(d.detection.id);
    msg.family(d.detection.family);
    for (size_t i = 0; i < 4; ++i) {
      msg.corners()[2 * i] = d.detection.corners[i].x();
      msg.corners()[2 * i + 1] = d.detection.corners[i].y();
    }
    msg.decision_margin(d.detection.decision_margin);
    msg.pose_valid(d.pose_valid);
    if (d.pose_valid) {
      msg.reprojection_error(d.pose.reprojection_error_px);
      msg.pose(msgs::to_pose(d.pose.X_CameraTag));
    }
    array.detections().push_back(msg);
  }
  detections_pub_.publish(array);
}

void ArtagExtrinsicsAdapter::on_arm_state(const proxfusion_msgs::msg::ArmState& state) {
  if (!msgs::is_valid(state.wrist_pose())) {
    node_.diagnostics().count("malformed/" + topics_.arm_state);
    PF_LOG_THROTTLED(Warn, 5.0) << "dropped an arm state with an invalid wrist pose";
    return;
  }
  estimator_.add_wrist_pose(msgs::to_stamp(state.header().stamp()), msgs::to_eigen(state.wrist_pose()));
  publish_if_updated();  // an image waiting for this state may have completed an estimate
}

void ArtagExtrinsicsAdapter::publish_if_updated() {
  if (!estimator_.take_update()) return;
  const ExtrinsicsEstimate& e = *estimator_.estimate();
  extrinsics_pub_.publish(msgs::to_transform_stamped(e.X_BaseCamera, e.stamp, topics_.base_frame_id, camera_frame_id_));
  proxfusion_msgs::msg::ExtrinsicsQuality quality;
  quality.header(msgs::make_header(e.stamp, topics_.base_frame_id));
  quality.frames_used(static_cast<uint32_t>(e.frames_used));
  quality.frames_rejected(static_cast<uint32_t>(e.frames_rejected));
  quality.reprojection_error_px(e.reprojection_error_px);
  quality.translation_spread_m(e.translation_spread_m);
  quality.rotation_spread_rad(e.rotation_spread_rad);
  quality.tag_id(estimator_.settings().tag_id);
  quality_pub_.publish(quality);
  node_.diagnostics().count("extrinsics/published");
  if (node_.diagnostics().health() != Health::kOk) {
    node_.diagnostics().set_health(Health::kOk);
    const Vector3 p = e.X_BaseCamera.translation();
    PF_LOG(Info) << "first extrinsics: camera at (" << p.x() << ", " << p.y() << ", " << p.z() << ") m in "
                 << topics_.base_frame_id << ", " << e.frames_used << " frames, reprojection "
                 << e.reprojection_error_px << " px";
  }
}

}  // namespace proxfusion::artag_extrinsics
