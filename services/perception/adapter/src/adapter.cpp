#include "proxfusion/perception/adapter.h"

#include <cmath>
#include <cstring>

#include "proxfusion/common/back_projection.h"
#include "proxfusion/common/log.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/msgs/plain_frame.h"
#include "proxfusion/msgs/validate.h"
#include "proxfusion/perception/settings.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::perception {

namespace {

constexpr uint8_t kFloat32 = 7;  // sensor_msgs/PointField
constexpr uint8_t kUint32 = 6;

int offset_of(const sensor_msgs::msg::PointCloud2& msg, const char* name, uint8_t a, uint8_t b) {
  for (const auto& field : msg.fields()) {
    if (field.name() == name && (field.datatype() == a || field.datatype() == b))
      return static_cast<int>(field.offset());
  }
  return -1;
}

sensor_msgs::msg::PointField field(const char* name, uint32_t offset, uint8_t datatype) {
  sensor_msgs::msg::PointField f;
  f.name(name);
  f.offset(offset);
  f.datatype(datatype);
  f.count(1);
  return f;
}

}  // namespace

std::string from_point_cloud2(const sensor_msgs::msg::PointCloud2& msg, Cloud* cloud) {
  static const char* const kRequired[] = {"x", "y", "z", nullptr};
  std::string problem = msgs::validate_point_cloud(msg, kRequired);  // sizes first: nothing allocated from a lie
  if (!problem.empty()) return problem;
  const size_t count = static_cast<size_t>(msg.width()) * msg.height();
  if (count == 0) return "empty cloud";
  const int x = msgs::field_offset(msg, "x"), y = msgs::field_offset(msg, "y"), z = msgs::field_offset(msg, "z");
  int rgb = offset_of(msg, "rgb", kFloat32, kUint32);
  if (rgb < 0) rgb = offset_of(msg, "rgba", kFloat32, kUint32);
  cloud->width = msg.width();
  cloud->height = msg.height();
  cloud->points.resize(count);
  const uint8_t* data = msg.data().data();
  const size_t step = msg.point_step();
  if (x == 0 && y == 4 && z == 8 && rgb == 12 && step == sizeof(CloudPoint)) {
    std::memcpy(cloud->points.data(), data, count * sizeof(CloudPoint));  // the camera_capture layout
  } else {
    for (size_t i = 0; i < count; ++i) {
      const uint8_t* p = data + i * step;
      CloudPoint& out = cloud->points[i];
      std::memcpy(&out.x, p + x, 4);
      std::memcpy(&out.y, p + y, 4);
      std::memcpy(&out.z, p + z, 4);
      out.rgb = 0;
      if (rgb >= 0) std::memcpy(&out.rgb, p + rgb, 4);
    }
  }
  return {};
}

std::string from_plain_frame(const proxfusion_msgs::msg::PlainRgbdFrame& frame, Cloud* cloud) {
  std::string problem = msgs::validate_plain_frame(frame);
  if (!problem.empty()) return problem;
  const uint32_t w = frame.width(), h = frame.height();
  cloud->width = w;
  cloud->height = h;
  cloud->points.resize(static_cast<size_t>(w) * h);
  static_assert(sizeof(CloudPoint) == kXyzrgbPointBytes, "perception's point is the packed XYZRGB point");
  DepthColorView view;
  view.depth = frame.depth().data();
  view.depth_row_pixels = w;
  view.color = frame.color().data();
  view.color_row_bytes = static_cast<size_t>(w) * 3;
  view.width = w;
  view.height = h;
  back_project_xyzrgb(view, PinholeModel{frame.fx(), frame.fy(), frame.cx(), frame.cy(), frame.depth_scale_m()},
                      reinterpret_cast<uint8_t*>(cloud->points.data()));
  return {};
}

sensor_msgs::msg::PointCloud2 clusters_to_point_cloud2(const Cloud& cloud, const FrameResult& frame,
                                                       const Isometry3& X_OutCamera,
                                                       const std_msgs::msg::Header& header) {
  sensor_msgs::msg::PointCloud2 msg;
  msg.header(header);
  msg.fields({field("x", 0, kFloat32), field("y", 4, kFloat32), field("z", 8, kFloat32), field("rgb", 12, kFloat32),
              field("track_id", 16, kUint32)});
  msg.point_step(20);
  size_t count = 0;
  for (const ObjectResult& object : frame.objects) count += object.indices.size();
  msg.data().resize(count * 20);
  uint8_t* out = msg.data().data();
  const Eigen::Isometry3f X = X_OutCamera.cast<float>();
  for (const ObjectResult& object : frame.objects) {
    for (int i : object.indices) {
      const CloudPoint& p = cloud.points[static_cast<size_t>(i)];
      const Eigen::Vector3f q = X * position(p);
      std::memcpy(out, q.data(), 12);
      std::memcpy(out + 12, &p.rgb, 4);
      std::memcpy(out + 16, &object.track_id, 4);
      out += 20;
    }
  }
  msg.width(static_cast<uint32_t>(count));
  msg.height(1);
  msg.row_step(static_cast<uint32_t>(count * 20));
  msg.is_bigendian(false);
  msg.is_dense(true);
  return msg;
}

PerceptionAdapter::PerceptionAdapter(Node& node, const pb::PerceptionConfig& config,
                                     std::shared_ptr<const ModelLibrary> library, ShareProvider share)
    : diagnostics_(node.diagnostics()),
      config_(config),
      pipeline_(pipeline_params(config), config.recognition().enabled() ? std::move(library) : nullptr),
      share_(std::move(share)) {
  const pb::PerceptionTopics& topics = config_.topics();
  objects_pub_ = node.advertise<proxfusion_msgs::msg::DetectedObjectArray>(topics.objects(), qos::kState);
  table_pub_ = node.advertise<proxfusion_msgs::msg::TablePlane>(topics.table(), qos::kLatched);
  clusters_pub_ = node.advertise<sensor_msgs::msg::PointCloud2>(topics.clusters(), qos::kSensorLarge);
  raw_sub_ = node.subscribe<geometry_msgs::msg::TransformStamped>(
      topics.raw_extrinsics(), qos::kLatched,
      [this](const geometry_msgs::msg::TransformStamped& m) { on_extrinsics(m, false); });
  corrected_sub_ = node.subscribe<geometry_msgs::msg::TransformStamped>(
      topics.corrected_extrinsics(), qos::kLatched,
      [this](const geometry_msgs::msg::TransformStamped& m) { on_extrinsics(m, true); });
  if (!topics.calibration_status().empty()) {
    status_sub_ = node.subscribe<proxfusion_msgs::msg::CalibrationStatus>(
        topics.calibration_status(), qos::kLatched,
        [this](const proxfusion_msgs::msg::CalibrationStatus& m) { on_calibration_status(m); });
    diagnostics_.counter("frames/camera_scaled");
  }
  // A mailbox of one: the latest frame waits, older ones are dropped (and counted) while we work.
  // Sharing, four: every replica hears every frame (the share is decided in the callback), and the
  // frames are spread by a hash, so a replica's own may come several in a row among the others'.
  const SubscribeOptions mailbox{share_ ? size_t{4} : size_t{1}};
  const bool frames = config_.camera_input() == pb::PerceptionConfig::FRAMES;
  const std::string& input = frames ? topics.frames() : topics.points();
  if (frames) {
    // Read where camera_capture wrote it (data-sharing on this host): back-projected straight out
    // of the writer's pool, with no copy of the 1.5 MB in between.
    input_sub_ = node.subscribe_in_place<proxfusion_msgs::msg::PlainRgbdFrame>(
        input, qos::kFrames,
        [this](const proxfusion_msgs::msg::PlainRgbdFrame& m, const SampleCheck& check) { on_frame(m, check); },
        mailbox);
    diagnostics_.counter("frames/torn");
  } else {
    input_sub_ = node.subscribe<sensor_msgs::msg::PointCloud2>(
        input, qos::kSensorLarge, [this](const sensor_msgs::msg::PointCloud2& m) { on_cloud(m); }, mailbox);
  }
  if (share_) {
    // The replicas' results, this one's included (adopting its own changes nothing).
    shared_sub_ = node.subscribe<proxfusion_msgs::msg::DetectedObjectArray>(
        topics.objects(), qos::kState,
        [this](const proxfusion_msgs::msg::DetectedObjectArray& m) { on_shared_objects(m); }, SubscribeOptions{16});
    diagnostics_.counter("frames/other_replicas");
  }
  for (const char* name : {"frames/processed", "frames/no_table", "objects/published", "objects/recognized"}) {
    diagnostics_.counter(name);
  }
  diagnostics_.counter("malformed/" + input);
  diagnostics_.counter("dropped/" + input);
  diagnostics_.set_health(Health::kOk, pipeline_.recognizer() ? "recognising" : "recognition disabled");
  PF_LOG(Info) << "perception: " << input << " -> " << topics.objects() << ", "
               << (pipeline_.recognizer() ? std::to_string(pipeline_.recognizer()->library().models.size()) + " models"
                                          : std::string("no recognition"));
}

void PerceptionAdapter::on_extrinsics(const geometry_msgs::msg::TransformStamped& msg, bool corrected) {
  const std::string& topic = corrected ? config_.topics().corrected_extrinsics() : config_.topics().raw_extrinsics();
  std::string problem;
  if (!msgs::is_valid(msg.transform())) {
    problem = "non-finite translation or non-unit quaternion";
  } else if (msg.header().frame_id().empty()) {
    problem = "no parent frame";
  }
  if (!problem.empty()) {
    diagnostics_.count("malformed/" + topic);
    PF_LOG_THROTTLED(Warn, 5.0) << "dropped extrinsics on " << topic << ": " << problem;
    return;
  }
  Extrinsics& e = corrected ? corrected_ : raw_;
  e.received = true;
  e.X_ParentCamera = msgs::to_eigen(msg.transform());
  e.parent = msg.header().frame_id();
  e.child = msg.child_frame_id();
  e.stamp = msgs::to_stamp(msg.header().stamp());
}

void PerceptionAdapter::on_calibration_status(const proxfusion_msgs::msg::CalibrationStatus& msg) {
  const double scale = msg.camera_xy_scale();
  // 0: a publisher that does not fill the field, so no scale. A scale off by more than 50 % is no
  // focal-length correction (the calibration searches within 10 % by default): the status is
  // dropped and counted, and the scale held before stays.
  if (!msgs::is_valid(msg.corrected_extrinsics().transform()) || !std::isfinite(scale) ||
      (scale != 0.0 && (scale < 0.5 || scale > 1.5))) {
    diagnostics_.count("malformed/" + config_.topics().calibration_status());
    PF_LOG_THROTTLED(Warn, 5.0) << "dropped a calibration status with camera scale " << scale
                                << " or an unusable corrected transform";
    return;
  }
  camera_scale_.received = true;
  camera_scale_.X_BaseCamera_corrected = msgs::to_eigen(msg.corrected_extrinsics().transform());
  camera_scale_.xy_scale = scale == 0.0 ? 1.0 : scale;
}

bool PerceptionAdapter::is_mine(StampNs stamp) {
  if (!share_) return true;
  const ReplicaShare share = share_();
  pipeline_.tracker().set_id_slot(static_cast<uint32_t>(share.slot));
  if (frame_share(stamp, share.count) == share.slot) return true;
  diagnostics_.count("frames/other_replicas");
  return false;
}

void PerceptionAdapter::on_shared_objects(const proxfusion_msgs::msg::DetectedObjectArray& msg) {
  // Poses come in the output frame; the tracker keeps them in the camera frame, through the
  // extrinsics the message says were used (as this replica holds them).
  namespace C = proxfusion_msgs::msg::DetectedObjectArray_Constants;
  const Extrinsics* used = msg.extrinsics_source() == C::EXTRINSICS_CORRECTED ? &corrected_
                           : msg.extrinsics_source() == C::EXTRINSICS_RAW     ? &raw_
                                                                              : nullptr;
  if (used && !used->received) return;  // cannot place its poses yet; its next frame will do
  // Its poses are usable only through the same extrinsics (not those of before a correction).
  const bool same_extrinsics = !used || msgs::to_stamp(msg.extrinsics_stamp()) == used->stamp;
  const Isometry3 X_CameraOut = used ? used->X_ParentCamera.inverse() : Isometry3::Identity();
  std::vector<SharedTrack> tracks;
  tracks.reserve(msg.objects().size());
  for (const auto& o : msg.objects()) {
    SharedTrack t;
    t.track_id = o.track_id();
    t.centroid = msgs::to_eigen(o.centroid_camera());
    if (!t.centroid.allFinite()) {  // nothing to place it by: skipped and counted
      diagnostics_.count("malformed/" + config_.topics().objects());
      continue;
    }
    const Isometry3 pose = msgs::to_eigen(o.pose());
    // A label travels only with a usable pose and confidence (else the object is taken as unlabelled).
    if (o.label() != "unknown" && !o.label().empty() && same_extrinsics && pose.matrix().allFinite() &&
        std::isfinite(o.confidence())) {
      t.label = o.label();
      t.confidence = o.confidence();
      t.pose = X_CameraOut * pose;
    }
    t.recognized_this_frame = o.recognized_this_frame();
    tracks.push_back(std::move(t));
  }
  pipeline_.tracker().adopt(msgs::to_stamp(msg.header().stamp()), tracks);
}

void PerceptionAdapter::on_cloud(const sensor_msgs::msg::PointCloud2& msg) {
  if (!is_mine(msgs::to_stamp(msg.header().stamp()))) return;
  const std::string problem = from_point_cloud2(msg, &cloud_);
  const std::string& cloud_frame = msg.header().frame_id().empty() ? config_.camera_frame() : msg.header().frame_id();
  process_cloud(problem, msgs::to_stamp(msg.header().stamp()), cloud_frame, config_.topics().points());
}

void PerceptionAdapter::on_frame(const proxfusion_msgs::msg::PlainRgbdFrame& msg, const SampleCheck& check) {
  // A frame camera_capture overwrote while it waited here (longer than the writer's pool lasts):
  // dropped and counted, and the next frame is processed as usual.
  const auto torn = [&] {
    if (check.intact()) return false;
    diagnostics_.count("frames/torn");
    PF_LOG_THROTTLED(Warn, 5.0) << "dropped a frame that camera_capture overwrote while it waited here";
    return true;
  };
  const StampNs stamp = msgs::stamp_of(msg);
  // The stamp decides which replica's frame it is: a stamp read from a reused sample would be
  // another frame's, so a torn frame is counted torn, never another replica's.
  if (torn() || !is_mine(stamp)) return;
  const std::string problem = from_plain_frame(msg, &cloud_);
  std::string frame_id = msgs::text_of(msg.frame_id());
  if (frame_id.empty()) frame_id = config_.camera_frame();
  // Everything is read out of the sample now; the cloud may mix two frames if it was reused since.
  if (torn()) return;
  process_cloud(problem, stamp, frame_id, config_.topics().frames());
}

void PerceptionAdapter::process_cloud(std::string problem, StampNs stamp, const std::string& cloud_frame,
                                      const std::string& topic) {
  // The frame of the output: corrected extrinsics, else raw, else the camera's own.
  uint8_t source = proxfusion_msgs::msg::DetectedObjectArray_Constants::EXTRINSICS_NONE;
  const Extrinsics* used = nullptr;
  for (const Extrinsics* e : {&corrected_, &raw_}) {
    if (!e->received) continue;
    if (e->child != cloud_frame) {
      diagnostics_.count("extrinsics/frame_mismatch");
      PF_LOG_THROTTLED(Warn, 10.0) << "extrinsics for '" << e->child << "' do not apply to a cloud in '" << cloud_frame
                                   << "'";
      continue;
    }
    used = e;
    source = e == &corrected_ ? proxfusion_msgs::msg::DetectedObjectArray_Constants::EXTRINSICS_CORRECTED
                              : proxfusion_msgs::msg::DetectedObjectArray_Constants::EXTRINSICS_RAW;
    break;
  }
  const Isometry3 X_OutCamera = used ? used->X_ParentCamera : Isometry3::Identity();
  const std::string out_frame = used ? used->parent : cloud_frame;
  // The camera scale, with the corrected extrinsics it was fitted with only (the status and the
  // transform arrive on two topics, so for a moment after a change they may disagree).
  if (problem.empty() && used == &corrected_ && camera_scale_.received && camera_scale_.xy_scale != 1.0 &&
      camera_scale_.X_BaseCamera_corrected.isApprox(corrected_.X_ParentCamera, 1e-9)) {
    const auto m = static_cast<float>(camera_scale_.xy_scale);
    for (CloudPoint& p : cloud_.points) {  // NaN stays NaN
      p.x *= m;
      p.y *= m;
    }
    diagnostics_.count("frames/camera_scaled");
  }

  FrameResult frame;
  if (problem.empty()) {
    try {
      frame = pipeline_.process(cloud_, stamp, X_OutCamera);
    } catch (const std::exception& error) {  // a library failing on odd data: this frame only
      diagnostics_.count("errors/processing");
      PF_LOG_THROTTLED(Error, 5.0) << "processing a frame of " << topic << " failed: " << error.what();
      return;
    }
    if (frame.malformed) problem = frame.failure;
  }
  if (!problem.empty()) {
    diagnostics_.count("malformed/" + topic);
    PF_LOG_THROTTLED(Warn, 5.0) << "dropped a frame on " << topic << ": " << problem;
    return;
  }
  diagnostics_.count("timing/total_us", static_cast<uint64_t>(frame.timings.total_ms * 1000));
  diagnostics_.count("timing/segmentation_us", static_cast<uint64_t>(frame.timings.segmentation_ms * 1000));
  diagnostics_.count("timing/recognition_us", static_cast<uint64_t>(frame.timings.recognition_ms * 1000));
  if (frame.timings.background_errors > 0) {  // those objects keep their tracks' labels until the next recheck
    diagnostics_.count("errors/recognition", static_cast<uint64_t>(frame.timings.background_errors));
    PF_LOG_THROTTLED(Error, 5.0) << "recognition in the background failed on " << frame.timings.background_errors
                                 << " object(s)";
  }
  if (!frame.ok) {
    diagnostics_.count("frames/no_table");
    PF_LOG_THROTTLED(Warn, 5.0) << "no table in the cloud of " << topic << ": " << frame.failure;
    return;
  }
  diagnostics_.count("frames/processed");
  const std_msgs::msg::Header header = msgs::make_header(stamp, out_frame);

  proxfusion_msgs::msg::DetectedObjectArray objects;
  objects.header(header);
  objects.extrinsics_source(source);
  objects.extrinsics_stamp(msgs::to_time(used ? used->stamp : 0));
  objects.objects().reserve(frame.objects.size());
  for (const ObjectResult& o : frame.objects) {
    proxfusion_msgs::msg::DetectedObject d;
    d.track_id(o.track_id);
    d.label(o.label);
    d.confidence(o.confidence);
    d.recognized_this_frame(o.recognized_this_frame);
    d.pose(msgs::to_pose(o.pose));
    d.centroid(msgs::to_point(o.centroid));
    d.extent(msgs::to_vector3(o.extent));
    d.box_center(msgs::to_point(o.box_center));
    d.point_count(static_cast<uint32_t>(o.point_count));
    d.centroid_camera(msgs::to_point(o.centroid_camera));
    d.handle_visible(o.handle.visible);
    if (o.handle.visible) {
      d.handle_position(msgs::to_point(o.handle_position));
      d.handle_angle(o.handle_angle);
    }
    objects.objects().push_back(std::move(d));
    if (o.recognized_this_frame) diagnostics_.count("objects/recognized");
  }
  diagnostics_.count("objects/published", frame.objects.size());
  objects_pub_.publish(objects);

  proxfusion_msgs::msg::TablePlane table;
  table.header(header);
  Plane plane = frame.table_out;
  if (used && plane.normal.z() < 0) {  // base frame: "up" is +z
    plane.normal = -plane.normal;
    plane.offset = -plane.offset;
  }
  table.coefficients({plane.normal.x(), plane.normal.y(), plane.normal.z(), plane.offset});
  table.inlier_count(static_cast<uint32_t>(frame.segmentation.table.inlier_count));
  table.centroid(msgs::to_point(frame.table_centroid_out));
  table_pub_.publish(table);

  if (clusters_pub_.matched_subscribers() > 0) {  // a debug stream: built only when someone looks
    clusters_pub_.publish(clusters_to_point_cloud2(cloud_, frame, X_OutCamera, header));
  }
}

}  // namespace proxfusion::perception
