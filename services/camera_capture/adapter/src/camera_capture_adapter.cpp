#include "proxfusion/camera_capture/camera_capture_adapter.h"

#include <cstring>
#include <opencv2/imgproc.hpp>

#include "proxfusion/camera_capture/point_cloud.h"
#include "proxfusion/common/log.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/msgs/plain_frame.h"
#include "proxfusion/msgs/validate.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::camera_capture {

CameraTopics CameraTopics::for_camera(const std::string& camera_id) {
  const std::string prefix = "rt/" + camera_id;
  return {prefix + "/color/image_raw", prefix + "/depth/image_raw", prefix + "/color/camera_info", prefix + "/points",
          prefix + "/frame"};
}

std::string default_frame_id(const std::string& camera_id) { return camera_id + "_color_optical_frame"; }

std::string validate_camera_id(const std::string& camera_id) {
  if (camera_id.empty()) return "must not be empty";
  if (camera_id[0] >= '0' && camera_id[0] <= '9') return "must not start with a digit";
  for (char c : camera_id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    if (!ok) return std::string("may hold only letters, digits and '_' (has '") + c + "')";
  }
  return {};
}

// ---------------------------------------------------------------------------- conversions

std::string check_rgbd_frame(const proxfusion_msgs::msg::RgbdFrame& frame) {
  std::string problem = msgs::validate_camera_info(frame.camera_info());
  if (!problem.empty()) return "camera_info: " + problem;
  problem = msgs::validate_image(frame.color());
  if (!problem.empty()) return "colour: " + problem;
  problem = msgs::validate_image(frame.depth());
  if (!problem.empty()) return "depth: " + problem;
  const std::string& ce = frame.color().encoding();
  if (ce != "rgb8" && ce != "bgr8") return "colour encoding '" + ce + "' (expected rgb8 or bgr8)";
  const std::string& de = frame.depth().encoding();
  if (de != "16UC1" && de != "mono16") return "depth encoding '" + de + "' (expected 16UC1 millimetres)";
  const uint32_t w = frame.camera_info().width(), h = frame.camera_info().height();
  if (frame.color().width() != w || frame.color().height() != h) {
    return "colour is " + std::to_string(frame.color().width()) + "x" + std::to_string(frame.color().height()) +
           ", camera_info says " + std::to_string(w) + "x" + std::to_string(h);
  }
  if (frame.depth().width() != w || frame.depth().height() != h) {
    return "depth is " + std::to_string(frame.depth().width()) + "x" + std::to_string(frame.depth().height()) +
           ", camera_info says " + std::to_string(w) + "x" + std::to_string(h);
  }
  return {};
}

Intrinsics to_intrinsics(const sensor_msgs::msg::CameraInfo& info, double depth_scale) {
  Intrinsics k;
  k.width = info.width();
  k.height = info.height();
  k.fx = info.k()[0];
  k.cx = info.k()[2];
  k.fy = info.k()[4];
  k.cy = info.k()[5];
  k.depth_scale = depth_scale;
  k.distortion_model = info.distortion_model();
  k.d = info.d();
  return k;
}

namespace {

// A view of an Image's bytes (no copy); valid while the message lives.
cv::Mat view(const sensor_msgs::msg::Image& image, int type) {
  return cv::Mat(static_cast<int>(image.height()), static_cast<int>(image.width()), type,
                 const_cast<uint8_t*>(image.data().data()), image.step());
}

std_msgs::msg::Header header_of(const SourceFrame& frame, const std::string& frame_id) {
  return msgs::make_header(frame.stamp, frame_id);
}

void set_xyzrgb_fields(sensor_msgs::msg::PointCloud2& cloud) {
  const std::pair<const char*, uint32_t> layout[] = {
      {"x", kOffsetX}, {"y", kOffsetY}, {"z", kOffsetZ}, {"rgb", kOffsetRgb}};
  cloud.fields().clear();
  for (const auto& [name, offset] : layout) {
    sensor_msgs::msg::PointField field;
    field.name(name);
    field.offset(offset);
    field.datatype(sensor_msgs::msg::PointField_Constants::FLOAT32);
    field.count(1);
    cloud.fields().push_back(field);
  }
  cloud.is_bigendian(false);
  cloud.point_step(kPointStep);
}

}  // namespace

SourceFrame to_source_frame(const proxfusion_msgs::msg::RgbdFrame& frame) {
  const proxfusion_msgs::msg::RgbdFrame& msg = frame;
  SourceFrame out;
  out.stamp = msgs::to_stamp(msg.header().stamp());
  out.sequence = msg.sequence_number();
  out.intrinsics = to_intrinsics(msg.camera_info(), 0.001);  // 16UC1 depth is in millimetres
  out.origin = msg.header().frame_id();
  const cv::Mat color = view(msg.color(), CV_8UC3);
  if (msg.color().encoding() == "bgr8") {
    cv::cvtColor(color, out.images.color, cv::COLOR_BGR2RGB);
  } else {
    out.images.color = color.clone();
  }
  out.images.depth = view(msg.depth(), CV_16UC1).clone();
  return out;
}

sensor_msgs::msg::CameraInfo to_camera_info(const Intrinsics& intrinsics, const std_msgs::msg::Header& header) {
  const Intrinsics& k = intrinsics;
  sensor_msgs::msg::CameraInfo info;
  info.header(header);
  info.width(k.width);
  info.height(k.height);
  // An ideal pinhole is published as plumb_bob with zero coefficients, which every ROS 2 consumer
  // (image_geometry) understands.
  info.distortion_model(k.distortion_model.empty() ? "plumb_bob" : k.distortion_model);
  info.d(k.d.empty() && k.distortion_model.empty() ? std::vector<double>(5, 0.0) : k.d);
  info.k({k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0});
  info.r({1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0});
  info.p({k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0});
  return info;
}

sensor_msgs::msg::Image to_image(const cv::Mat& image, const std::string& encoding,
                                 const std_msgs::msg::Header& header) {
  sensor_msgs::msg::Image msg;
  msg.header(header);
  msg.width(static_cast<uint32_t>(image.cols));
  msg.height(static_cast<uint32_t>(image.rows));
  msg.encoding(encoding);
  msg.is_bigendian(0);
  const size_t row = static_cast<size_t>(image.cols) * image.elemSize();
  msg.step(static_cast<uint32_t>(row));
  msg.data().resize(row * static_cast<size_t>(image.rows));
  if (image.isContinuous()) {
    std::memcpy(msg.data().data(), image.data, msg.data().size());
  } else {
    for (int y = 0; y < image.rows; ++y)
      std::memcpy(msg.data().data() + row * static_cast<size_t>(y), image.ptr(y), row);
  }
  return msg;
}

sensor_msgs::msg::PointCloud2 to_point_cloud(const RgbdImage& images, const Intrinsics& intrinsics,
                                             const std_msgs::msg::Header& header) {
  sensor_msgs::msg::PointCloud2 cloud;
  cloud.header(header);
  cloud.height(static_cast<uint32_t>(images.depth.rows));
  cloud.width(static_cast<uint32_t>(images.depth.cols));
  set_xyzrgb_fields(cloud);
  cloud.row_step(cloud.width() * kPointStep);
  cloud.data().resize(static_cast<size_t>(cloud.row_step()) * cloud.height());
  depth_to_xyzrgb(images, intrinsics, cloud.data().data());
  cloud.is_dense(false);  // organized: missing depth stays in place as NaN
  return cloud;
}

sensor_msgs::msg::PointCloud2 to_point_cloud(const PackedCloud& cloud_in, const std_msgs::msg::Header& header) {
  const PackedCloud& packed = cloud_in;
  sensor_msgs::msg::PointCloud2 cloud;
  cloud.header(header);
  cloud.height(packed.height);
  cloud.width(packed.width);
  set_xyzrgb_fields(cloud);
  cloud.row_step(packed.width * kPointStep);
  cloud.data(packed.data);
  cloud.is_dense(packed.is_dense);
  return cloud;
}

std::string fill_plain_frame(const SourceFrame& frame, const std::string& frame_id, const FrameExtrinsics& extrinsics,
                             proxfusion_msgs::msg::PlainRgbdFrame* out) {
  const Intrinsics& k = frame.intrinsics;
  if (k.width > msgs::kPlainFrameMaxWidth || k.height > msgs::kPlainFrameMaxHeight) {
    return "frame of " + std::to_string(k.width) + "x" + std::to_string(k.height) + " is larger than 640x480";
  }
  if (!msgs::set_text(out->frame_id(), frame_id)) return "frame id '" + frame_id + "' is longer than 63 characters";
  if (!msgs::set_text(out->extrinsics_parent_frame(), extrinsics.parent)) {
    return "parent frame '" + extrinsics.parent + "' is longer than 63 characters";
  }
  out->fx(static_cast<float>(k.fx));
  out->fy(static_cast<float>(k.fy));
  out->cx(static_cast<float>(k.cx));
  out->cy(static_cast<float>(k.cy));
  out->depth_scale_m(static_cast<float>(k.depth_scale));
  const Eigen::Vector3d t = extrinsics.X_ParentCamera.translation();
  const Eigen::Quaterniond q(extrinsics.X_ParentCamera.rotation());
  out->extrinsics_translation_m({static_cast<float>(t.x()), static_cast<float>(t.y()), static_cast<float>(t.z())});
  out->extrinsics_rotation_xyzw(
      {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()), static_cast<float>(q.w())});
  out->extrinsics_source(extrinsics.source);
  msgs::set_stamp(*out, frame.stamp);
  out->sequence_number(frame.sequence);
  out->width(k.width);
  out->height(k.height);
  // Rows packed, width * bytes per pixel apart (the frame's Mats may have padded rows).
  const size_t depth_row = static_cast<size_t>(k.width) * 2, color_row = static_cast<size_t>(k.width) * 3;
  uint8_t* depth = reinterpret_cast<uint8_t*>(out->depth().data());
  uint8_t* color = out->color().data();
  if (frame.images.depth.isContinuous() && frame.images.color.isContinuous()) {
    std::memcpy(depth, frame.images.depth.data, depth_row * k.height);
    std::memcpy(color, frame.images.color.data, color_row * k.height);
  } else {
    for (uint32_t v = 0; v < k.height; ++v) {
      std::memcpy(depth + depth_row * v, frame.images.depth.ptr(static_cast<int>(v)), depth_row);
      std::memcpy(color + color_row * v, frame.images.color.ptr(static_cast<int>(v)), color_row);
    }
  }
  return {};
}

// ---------------------------------------------------------------------------- sim source

SimSource::SimSource(Node& node, std::string topic, size_t queue_depth)
    : node_(node), topic_(std::move(topic)), queue_depth_(queue_depth) {}

void SimSource::start(Callbacks callbacks) {
  subscription_ = node_.subscribe<proxfusion_msgs::msg::RgbdFrame>(
      topic_, qos::kSensorLarge,
      [this, callbacks](const proxfusion_msgs::msg::RgbdFrame& msg) {
        // Bad input: dropped, counted, logged (throttled); the next frame is handled normally.
        const std::string problem = check_rgbd_frame(msg);
        if (!problem.empty()) {
          if (callbacks.on_drop) callbacks.on_drop("malformed/" + topic_, problem);
          return;
        }
        if (callbacks.on_frame) callbacks.on_frame(to_source_frame(msg));
      },
      SubscribeOptions{queue_depth_});
}

void SimSource::stop() { subscription_.reset(); }

// ---------------------------------------------------------------------------- adapter

CameraCaptureAdapter::CameraCaptureAdapter(Node& node, const CaptureSettings& settings,
                                           std::unique_ptr<FrameSource> source)
    : node_(node),
      settings_(settings),
      topics_(CameraTopics::for_camera(settings.camera_id)),
      frame_id_(settings.frame_id.empty() ? default_frame_id(settings.camera_id) : settings.frame_id),
      source_(std::move(source)) {
  color_pub_ = node_.advertise<sensor_msgs::msg::Image>(topics_.color, qos::kSensorLarge);
  depth_pub_ = node_.advertise<sensor_msgs::msg::Image>(topics_.depth, qos::kSensorLarge);
  info_pub_ = node_.advertise<sensor_msgs::msg::CameraInfo>(topics_.camera_info, qos::kLatched);
  if (settings_.publish_points)
    points_pub_ = node_.advertise<sensor_msgs::msg::PointCloud2>(topics_.points, qos::kSensorLarge);
  if (settings_.publish_plain_frames) {
    frame_pub_ = node_.advertise<proxfusion_msgs::msg::PlainRgbdFrame>(topics_.frame, qos::kFrames);
    for (const char* name : {"frames/plain_published", "frames/plain_copied", "frames/too_large_for_plain_frame"}) {
      node_.diagnostics().counter(name);
    }
    if (!settings_.raw_extrinsics_topic.empty()) {
      raw_extrinsics_sub_ = node_.subscribe<geometry_msgs::msg::TransformStamped>(
          settings_.raw_extrinsics_topic, qos::kLatched,
          [this](const geometry_msgs::msg::TransformStamped& m) { on_extrinsics(m, false); });
    }
    if (!settings_.corrected_extrinsics_topic.empty()) {
      corrected_extrinsics_sub_ = node_.subscribe<geometry_msgs::msg::TransformStamped>(
          settings_.corrected_extrinsics_topic, qos::kLatched,
          [this](const geometry_msgs::msg::TransformStamped& m) { on_extrinsics(m, true); });
    }
  }
  FrameSource::Callbacks callbacks;
  callbacks.on_frame = [this](SourceFrame&& frame) { on_frame(std::move(frame)); };
  callbacks.on_drop = [this](const std::string& counter, const std::string& reason) { on_drop(counter, reason); };
  source_->start(std::move(callbacks));
  PF_LOG(Info) << "camera '" << settings_.camera_id << "' from " << source_->describe() << " -> rt/"
               << settings_.camera_id << "/..., frame " << frame_id_;
}

CameraCaptureAdapter::~CameraCaptureAdapter() { source_->stop(); }

void CameraCaptureAdapter::on_frame(SourceFrame&& frame) {
  // Frames reach the service thread through the executor; a source thread never publishes.
  if (in_flight_->load() >= 2) {
    node_.diagnostics().count("dropped/source_frames");
    PF_LOG_THROTTLED(Warn, 5.0) << "service thread behind the device rate: frame dropped";
    return;
  }
  in_flight_->fetch_add(1);
  auto shared = std::make_shared<SourceFrame>(std::move(frame));
  node_.executor().post([this, shared, in_flight = in_flight_] {
    in_flight->fetch_sub(1);
    publish(*shared);
  });
}

void CameraCaptureAdapter::on_drop(const std::string& counter, const std::string& reason) {
  node_.diagnostics().count(counter);
  PF_LOG_THROTTLED(Warn, 5.0) << "dropped a frame (" << counter << "): " << reason;
}

void CameraCaptureAdapter::on_extrinsics(const geometry_msgs::msg::TransformStamped& msg, bool corrected) {
  // Extrinsics of another camera are not this one's; a malformed transform is dropped and
  // counted, and the frames keep the last good one.
  if (msg.child_frame_id() != frame_id_) return;
  const std::string& topic = corrected ? settings_.corrected_extrinsics_topic : settings_.raw_extrinsics_topic;
  if (!msgs::is_valid(msg.transform()) || msg.header().frame_id().empty()) {
    node_.diagnostics().count("malformed/" + topic);
    PF_LOG_THROTTLED(Warn, 5.0) << "dropped extrinsics on " << topic << ": not finite, not unit or without parent";
    return;
  }
  FrameExtrinsics& e = corrected ? corrected_ : raw_;
  e.source = corrected ? proxfusion_msgs::msg::DetectedObjectArray_Constants::EXTRINSICS_CORRECTED
                       : proxfusion_msgs::msg::DetectedObjectArray_Constants::EXTRINSICS_RAW;
  e.parent = msg.header().frame_id();
  e.X_ParentCamera = msgs::to_eigen(msg.transform());
}

void CameraCaptureAdapter::publish_plain_frame(const SourceFrame& frame) {
  const FrameExtrinsics& extrinsics =
      corrected_.source != 0 ? corrected_ : raw_;  // corrected first, as perception chooses
  auto sample = frame_pub_.loan();
  const std::string problem = fill_plain_frame(frame, frame_id_, extrinsics, sample.get());
  if (!problem.empty()) {
    // The ROS topics still carry this frame; the plain one cannot hold it.
    node_.diagnostics().count("frames/too_large_for_plain_frame");
    PF_LOG_THROTTLED(Warn, 30.0) << "no plain frame: " << problem;
    return;  // the loan goes back unpublished
  }
  node_.diagnostics().count(sample.lent() ? "frames/plain_published" : "frames/plain_copied");
  frame_pub_.publish(std::move(sample));
}

void CameraCaptureAdapter::publish(const SourceFrame& frame) {
  const std_msgs::msg::Header header = header_of(frame, frame_id_);
  if (!frame.has_images()) {
    // Points-only frame (replayed PCD).
    if (points_pub_) points_pub_.publish(to_point_cloud(frame.points, header));
    node_.diagnostics().count("frames/published");
    return;
  }
  // Frames of every source pass the same check: a device or file delivering something else than
  // its intrinsics say is dropped, not published half-consistent.
  std::string problem = validate(frame.intrinsics);
  if (problem.empty()) problem = validate(frame.images, frame.intrinsics);
  if (!problem.empty()) {
    on_drop("malformed/source_frames", problem + " (" + frame.origin + ")");
    return;
  }
  if (frame_pub_) publish_plain_frame(frame);
  info_pub_.publish(to_camera_info(frame.intrinsics, header));
  // The heavy ROS-compatible topics only while someone reads them (each is a copy or a pass over
  // the frame: 0.9 MB, 0.6 MB, 4.9 MB).
  if (color_pub_.matched_subscribers() > 0) color_pub_.publish(to_image(frame.images.color, "rgb8", header));
  if (depth_pub_.matched_subscribers() > 0) depth_pub_.publish(to_image(frame.images.depth, "16UC1", header));
  if (points_pub_ && points_pub_.matched_subscribers() > 0) {
    points_pub_.publish(to_point_cloud(frame.images, frame.intrinsics, header));
  }
  node_.diagnostics().count("frames/published");
}

}  // namespace proxfusion::camera_capture
