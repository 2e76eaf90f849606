// The adapter over the in-process transport: images, camera_info and arm states in; latched
// extrinsics, quality and detections out; bad input counted.
#include "proxfusion/artag_extrinsics/artag_extrinsics_adapter.h"

#include <gtest/gtest.h>

#include <cstring>
#include <optional>

#include "scene.pb.h"

#include "artag_extrinsics.pb.h"
#include "proxfusion/artag_extrinsics/testing/cases.h"
#include "proxfusion/common/config.h"
#include "proxfusion/common/proto_geometry.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/msgs/plain_frame.h"
#include "proxfusion/topics.h"
#include "proxfusion/transport/fake_node.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::artag_extrinsics {
namespace {

using namespace std::chrono_literals;

sensor_msgs::msg::Image image_msg(const cv::Mat& rgb, StampNs stamp) {
  sensor_msgs::msg::Image m;
  m.header(msgs::make_header(stamp, "camera_color_optical_frame"));
  m.width(static_cast<uint32_t>(rgb.cols));
  m.height(static_cast<uint32_t>(rgb.rows));
  m.encoding("rgb8");
  m.step(static_cast<uint32_t>(rgb.cols * 3));
  m.data().assign(rgb.data, rgb.data + rgb.total() * 3);
  return m;
}

sensor_msgs::msg::CameraInfo info_msg(const PinholeCamera& c) {
  sensor_msgs::msg::CameraInfo m;
  m.header(msgs::make_header(0, "camera_color_optical_frame"));
  m.width(640);
  m.height(480);
  m.distortion_model("plumb_bob");
  m.d(std::vector<double>(5, 0.0));
  m.k({c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0});
  return m;
}

proxfusion_msgs::msg::ArmState arm_msg(StampNs stamp, const Isometry3& X_BaseWrist) {
  proxfusion_msgs::msg::ArmState m;
  m.header(msgs::make_header(stamp, "base"));
  m.wrist_pose(msgs::to_pose(X_BaseWrist));
  m.tool_pose(msgs::to_pose(X_BaseWrist));
  return m;
}

// The plain frame camera_capture would publish for this colour image (depth left empty).
std::shared_ptr<proxfusion_msgs::msg::PlainRgbdFrame> plain_frame_msg(const cv::Mat& rgb, StampNs stamp,
                                                                      const PinholeCamera& c) {
  auto m = std::make_shared<proxfusion_msgs::msg::PlainRgbdFrame>();
  m->width(static_cast<uint32_t>(rgb.cols));
  m->height(static_cast<uint32_t>(rgb.rows));
  m->fx(static_cast<float>(c.fx));
  m->fy(static_cast<float>(c.fy));
  m->cx(static_cast<float>(c.cx));
  m->cy(static_cast<float>(c.cy));
  m->depth_scale_m(0.001f);
  msgs::set_stamp(*m, stamp);
  msgs::set_text(m->frame_id(), "camera_color_optical_frame");
  std::memcpy(m->color().data(), rgb.data, rgb.total() * 3);
  return m;
}

struct Bench {
  explicit Bench(bool use_frames = false) {
    EstimatorSettings settings;
    settings.X_WristTag = testing::default_nominal_mounting();
    AdapterTopics topics;
    topics.use_frames = use_frames;
    adapter = std::make_unique<ArtagExtrinsicsAdapter>(service, settings, topics);
    frame_pub = test.advertise<proxfusion_msgs::msg::PlainRgbdFrame>(topics::kCameraFrame, qos::kFrames);
    image_pub = test.advertise<sensor_msgs::msg::Image>(topics::kColorImage, qos::kSensorLarge);
    info_pub = test.advertise<sensor_msgs::msg::CameraInfo>(topics::kCameraInfo, qos::kLatched);
    arm_pub = test.advertise<proxfusion_msgs::msg::ArmState>(topics::kArmState, qos::kState);
    subs.push_back(test.subscribe<proxfusion_msgs::msg::TagDetectionArray>(
        topics::kTagDetections, qos::kSensor, [this](const auto& m) { detections.push_back(m); }));
  }
  bool spin_until(const std::function<bool()>& done) { return executor.spin_until(done, 5s); }
  // Arm states bracketing the frame, then the image; waits until the image is processed.
  void play(const testing::ExtrinsicsFrame& f) {
    arm_pub.publish(arm_msg(f.stamp - 5'000'000, f.X_BaseWrist));
    arm_pub.publish(arm_msg(f.stamp + 5'000'000, f.X_BaseWrist));
    const size_t before = detections.size();
    if (frame_camera) {
      frame_pub.publish(*plain_frame_msg(f.color, f.stamp, *frame_camera));
    } else {
      image_pub.publish(image_msg(f.color, f.stamp));
    }
    EXPECT_TRUE(spin_until([&] { return detections.size() > before; }));
  }
  std::optional<PinholeCamera> frame_camera;  ///< set: play() sends plain frames with these intrinsics

  FakeBus bus;
  Executor executor;
  Diagnostics service_diagnostics, test_diagnostics;
  FakeNode service{bus, executor, service_diagnostics};
  FakeNode test{bus, executor, test_diagnostics};
  std::unique_ptr<ArtagExtrinsicsAdapter> adapter;
  Publisher<sensor_msgs::msg::Image> image_pub;
  Publisher<proxfusion_msgs::msg::PlainRgbdFrame> frame_pub;
  Publisher<sensor_msgs::msg::CameraInfo> info_pub;
  Publisher<proxfusion_msgs::msg::ArmState> arm_pub;
  std::vector<Subscription> subs;
  std::vector<proxfusion_msgs::msg::TagDetectionArray> detections;
};

TEST(ArtagExtrinsicsAdapter, PublishesLatchedExtrinsicsFromImagesAndArmStates) {
  const Isometry3 mount = testing::default_nominal_mounting();
  const auto c = testing::synthetic_extrinsics_case("adapter", mount, mount, 14, 5);
  Bench b;
  b.info_pub.publish(info_msg(c.camera));
  for (const auto& f : c.frames) b.play(f);
  ASSERT_TRUE(b.adapter->estimate().has_value());
  EXPECT_EQ(b.service_diagnostics.health(), Health::kOk);

  // A subscriber that joins now still gets the last extrinsics and quality.
  std::vector<geometry_msgs::msg::TransformStamped> transforms;
  std::vector<proxfusion_msgs::msg::ExtrinsicsQuality> qualities;
  auto t_sub = b.test.subscribe<geometry_msgs::msg::TransformStamped>(topics::kRawExtrinsics, qos::kLatched,
                                                                      [&](const auto& m) { transforms.push_back(m); });
  auto q_sub = b.test.subscribe<proxfusion_msgs::msg::ExtrinsicsQuality>(
      topics::kRawExtrinsicsQuality, qos::kLatched, [&](const auto& m) { qualities.push_back(m); });
  ASSERT_TRUE(b.spin_until([&] { return !transforms.empty() && !qualities.empty(); }));
  EXPECT_EQ(transforms.back().header().frame_id(), "base");
  EXPECT_EQ(transforms.back().child_frame_id(), "camera_color_optical_frame");
  EXPECT_EQ(msgs::to_stamp(transforms.back().header().stamp()), c.frames.back().stamp);
  const PoseDifference error = pose_difference(msgs::to_eigen(transforms.back().transform()), c.X_BaseCamera_true);
  EXPECT_LT(error.translation, 0.01);
  EXPECT_LT(error.rotation, 0.01);
  EXPECT_GE(qualities.back().frames_used(), 10u);
  EXPECT_EQ(qualities.back().tag_id(), 0);
  EXPECT_GT(qualities.back().reprojection_error_px(), 0.0);

  // Detections: one per image, our tag with its pose and corners in the library's order.
  ASSERT_EQ(b.detections.size(), c.frames.size());
  ASSERT_EQ(b.detections.back().detections().size(), 1u);
  const auto& d = b.detections.back().detections()[0];
  EXPECT_TRUE(d.pose_valid());
  EXPECT_EQ(d.family(), "tag36h11");
  EXPECT_LT(d.corners()[0], d.corners()[2]);  // corner 0 left of corner 1 (upright tag)
}

TEST(ArtagExtrinsicsAdapter, ThePlainFrameGivesTheExtrinsicsTheImageGives) {
  const Isometry3 mount = testing::default_nominal_mounting();
  const auto c = testing::synthetic_extrinsics_case("adapter_frames", mount, mount, 14, 5);
  const auto play_all = [&](Bench& b) {
    b.info_pub.publish(info_msg(c.camera));
    for (const auto& f : c.frames) b.play(f);
  };
  Bench from_images;
  play_all(from_images);
  Bench from_frames(/*use_frames=*/true);
  from_frames.frame_camera = c.camera;
  play_all(from_frames);
  ASSERT_TRUE(from_images.adapter->estimate().has_value());
  ASSERT_TRUE(from_frames.adapter->estimate().has_value());
  // The same pixels and stamps: the same estimate.
  const PoseDifference d =
      pose_difference(from_frames.adapter->estimate()->X_BaseCamera, from_images.adapter->estimate()->X_BaseCamera);
  EXPECT_LT(d.translation, 1e-9);
  EXPECT_LT(d.rotation, 1e-9);
  EXPECT_EQ(from_frames.detections.back().header().frame_id(), "camera_color_optical_frame");
  EXPECT_EQ(msgs::to_stamp(from_frames.detections.back().header().stamp()), c.frames.back().stamp);

  // A frame that fails the plain-frame check is dropped and counted on the frame topic.
  auto bad = plain_frame_msg(c.frames[0].color, c.frames[0].stamp, c.camera);
  bad->fx(-1.0f);
  from_frames.frame_pub.publish(*bad);
  ASSERT_TRUE(from_frames.spin_until(
      [&] { return from_frames.service_diagnostics.value(std::string("malformed/") + topics::kCameraFrame) == 1; }));

  // A frame the writer overwrote before the adapter was done reading it in place: dropped and
  // counted, no detections from it, the estimate stays; the next intact frame is used.
  const size_t detections_before = from_frames.detections.size();
  const Isometry3 estimate_before = from_frames.adapter->estimate()->X_BaseCamera;
  from_frames.bus.set_in_place_samples_intact(false);
  from_frames.frame_pub.publish(*plain_frame_msg(c.frames[1].color, c.frames.back().stamp + 1, c.camera));
  ASSERT_TRUE(from_frames.spin_until([&] { return from_frames.service_diagnostics.value("images/torn") == 1; }));
  EXPECT_EQ(from_frames.detections.size(), detections_before);
  EXPECT_TRUE(from_frames.adapter->estimate()->X_BaseCamera.isApprox(estimate_before));
  from_frames.bus.set_in_place_samples_intact(true);
  from_frames.play(c.frames[1]);
  EXPECT_EQ(from_frames.service_diagnostics.value("images/torn"), 1u);
}

TEST(ArtagExtrinsicsAdapter, BadInputIsCountedAndTheLastExtrinsicsStay) {
  const Isometry3 mount = testing::default_nominal_mounting();
  const auto c = testing::synthetic_extrinsics_case("adapter_bad", mount, mount, 12, 6);
  Bench b;
  // An image before any camera_info.
  b.image_pub.publish(image_msg(c.frames[0].color, c.frames[0].stamp));
  ASSERT_TRUE(b.spin_until([&] { return b.service_diagnostics.value("images/no_camera_info") == 1; }));
  // Zero intrinsics are not intrinsics.
  sensor_msgs::msg::CameraInfo zero = info_msg(c.camera);
  zero.k({0.0, 0.0, 319.5, 0.0, 0.0, 239.5, 0.0, 0.0, 1.0});
  b.info_pub.publish(zero);
  ASSERT_TRUE(b.spin_until([&] { return b.service_diagnostics.value("malformed/rt/camera/color/camera_info") == 1; }));
  b.info_pub.publish(info_msg(c.camera));
  for (const auto& f : c.frames) b.play(f);
  ASSERT_TRUE(b.adapter->estimate().has_value());
  const Isometry3 good = b.adapter->estimate()->X_BaseCamera;

  sensor_msgs::msg::Image truncated = image_msg(c.frames[0].color, c.frames.back().stamp + 1);
  truncated.data().resize(100);
  b.image_pub.publish(truncated);
  ASSERT_TRUE(b.spin_until([&] { return b.service_diagnostics.value("malformed/rt/camera/color/image_raw") == 1; }));
  sensor_msgs::msg::Image depth_like = image_msg(c.frames[0].color, c.frames.back().stamp + 2);
  depth_like.encoding("16UC1");
  depth_like.step(640 * 2);
  depth_like.data().resize(640 * 480 * 2);
  b.image_pub.publish(depth_like);
  ASSERT_TRUE(b.spin_until([&] { return b.service_diagnostics.value("malformed/rt/camera/color/image_raw") == 2; }));
  proxfusion_msgs::msg::ArmState nan_state = arm_msg(c.frames.back().stamp + 3, Isometry3::Identity());
  nan_state.wrist_pose().position().x(std::nan(""));
  b.arm_pub.publish(nan_state);
  ASSERT_TRUE(b.spin_until([&] { return b.service_diagnostics.value("malformed/rt/robot/arm/state") == 1; }));
  // No tag in view.
  testing::ExtrinsicsFrame empty = c.frames[0];
  empty.stamp = c.frames.back().stamp + 100'000'000;
  empty.color = cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 110, 100));
  b.play(empty);
  EXPECT_EQ(b.service_diagnostics.value("tags/none_in_view"), 1u);
  EXPECT_TRUE(b.adapter->estimate()->X_BaseCamera.isApprox(good));
}

// The system is told one nominal mounting; the simulator's scenes must state the same one as their
// nominal mounting, or the designed calibration error is not the one the experiments get.
TEST(ArtagExtrinsicsAdapter, TheShippedConfigStatesTheNominalMountingOfEveryShippedScene) {
  pb::ArtagExtrinsicsConfig config;
  ConfigFile::load(std::string(PROXFUSION_SOURCE_DIR) + "/deploy/config/artag_extrinsics.textproto", &config);
  const EstimatorSettings s = estimator_settings(config);
  for (const char* scene_name : {"cubes", "cubes_rotation_error", "mug", "basket", "staircase"}) {
    pb::Scene scene;
    ConfigFile::load(std::string(PROXFUSION_SOURCE_DIR) + "/deploy/scenes/" + scene_name + ".textproto", &scene);
    const Isometry3 nominal = to_eigen(scene.tag().nominal_mounting());
    EXPECT_TRUE(s.X_WristTag.isApprox(nominal, 1e-6)) << scene_name;
    EXPECT_EQ(scene.tag().id(), 0u) << scene_name;
    EXPECT_DOUBLE_EQ(scene.tag().size(), 0.06) << scene_name;
  }
  EXPECT_EQ(s.tag_id, 0);
  EXPECT_DOUBLE_EQ(s.tag_size, 0.06);
  EXPECT_EQ(s.detector.family, "tag36h11");
  const AdapterTopics t = adapter_topics(config);
  EXPECT_EQ(t.extrinsics, topics::kRawExtrinsics);
  EXPECT_EQ(t.image, topics::kColorImage);
  EXPECT_TRUE(t.use_frames);  // the plain frame by default
  EXPECT_EQ(t.frame, topics::kCameraFrame);
  EXPECT_EQ(t.arm_state, topics::kArmState);
}

// The estimator's defaults live in the schema (artag_extrinsics.proto) and again in the core
// structs; they must agree, so that the core with its defaults runs what an empty config runs.
#define EXPECT_SAME_DEFAULT(field) EXPECT_EQ(from_schema.field, core.field) << #field
#define EXPECT_SAME_DEFAULT_DOUBLE(field) EXPECT_DOUBLE_EQ(from_schema.field, core.field) << #field

TEST(ArtagExtrinsicsConfig, CoreDefaultsAreTheSchemaDefaults) {
  const EstimatorSettings from_schema = estimator_settings(pb::ArtagExtrinsicsConfig());
  const EstimatorSettings core;
  EXPECT_SAME_DEFAULT(detector.family);
  EXPECT_SAME_DEFAULT_DOUBLE(detector.quad_decimate);
  EXPECT_SAME_DEFAULT_DOUBLE(detector.quad_sigma);
  EXPECT_SAME_DEFAULT(detector.refine_edges);
  EXPECT_SAME_DEFAULT_DOUBLE(detector.decode_sharpening);
  EXPECT_SAME_DEFAULT(detector.max_hamming);
  EXPECT_SAME_DEFAULT(detector.threads);
  EXPECT_SAME_DEFAULT(tag_id);
  EXPECT_SAME_DEFAULT_DOUBLE(tag_size);
  EXPECT_SAME_DEFAULT(window.size);
  EXPECT_SAME_DEFAULT(window.min_frames);
  EXPECT_SAME_DEFAULT_DOUBLE(window.outlier_k);
  EXPECT_SAME_DEFAULT_DOUBLE(window.outlier_floor_translation_m);
  EXPECT_SAME_DEFAULT_DOUBLE(window.outlier_floor_rotation_rad);
  EXPECT_SAME_DEFAULT_DOUBLE(window.max_translation_spread_m);
  EXPECT_SAME_DEFAULT_DOUBLE(window.max_rotation_spread_rad);
  EXPECT_SAME_DEFAULT(window.joint_refinement);
  EXPECT_SAME_DEFAULT_DOUBLE(window.max_joint_reprojection_error_px);
  EXPECT_SAME_DEFAULT_DOUBLE(max_view_angle_rad);
  EXPECT_SAME_DEFAULT_DOUBLE(max_reprojection_error_px);
  EXPECT_SAME_DEFAULT_DOUBLE(min_decision_margin);
  EXPECT_SAME_DEFAULT(arm_state_max_gap_ns);
  EXPECT_SAME_DEFAULT(max_pending_observations);
}

TEST(ArtagExtrinsicsAdapter, AConfigWithoutTheMountingIsRefused) {
  pb::ArtagExtrinsicsConfig config;
  EXPECT_THROW(ConfigFile::parse("tag_id: 0\n", "no_mount.textproto", &config), ConfigError);
}

}  // namespace
}  // namespace proxfusion::artag_extrinsics
