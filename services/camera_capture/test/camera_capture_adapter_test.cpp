#include "proxfusion/camera_capture/camera_capture_adapter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "proxfusion/msgs/convert.h"
#include "proxfusion/msgs/plain_frame.h"
#include "proxfusion/msgs/validate.h"
#include "proxfusion/topics.h"
#include "proxfusion/transport/fake_node.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::camera_capture {
namespace {

using namespace std::chrono_literals;
using proxfusion_msgs::msg::RgbdFrame;

RgbdFrame make_frame(uint32_t width, uint32_t height, StampNs stamp) {
  RgbdFrame frame;
  frame.header(msgs::make_header(stamp, "camera_color_optical_frame"));
  sensor_msgs::msg::Image color;
  color.width(width);
  color.height(height);
  color.encoding("rgb8");
  color.step(width * 3);
  color.data().assign(static_cast<size_t>(width) * height * 3, 0);
  for (size_t i = 0; i < color.data().size(); i += 3) {
    color.data()[i] = 11;
    color.data()[i + 1] = 22;
    color.data()[i + 2] = 33;
  }
  sensor_msgs::msg::Image depth;
  depth.width(width);
  depth.height(height);
  depth.encoding("16UC1");
  depth.step(width * 2);
  depth.data().assign(static_cast<size_t>(width) * height * 2, 0);
  for (size_t i = 2; i < depth.data().size(); i += 2) {  // pixel 0 has no return; the rest 1.0 m
    const uint16_t mm = 1000;
    std::memcpy(&depth.data()[i], &mm, 2);
  }
  sensor_msgs::msg::CameraInfo info;
  info.width(width);
  info.height(height);
  info.k({570.3, 0.0, (width - 1) / 2.0, 0.0, 570.3, (height - 1) / 2.0, 0.0, 0.0, 1.0});
  frame.color(color);
  frame.depth(depth);
  frame.camera_info(info);
  return frame;
}

struct Received {
  std::vector<sensor_msgs::msg::Image> colors, depths;
  std::vector<sensor_msgs::msg::CameraInfo> infos;
  std::vector<sensor_msgs::msg::PointCloud2> clouds;
  std::vector<std::shared_ptr<proxfusion_msgs::msg::PlainRgbdFrame>> frames;  // 1.5 MB each: on the heap
};

struct Bench {
  explicit Bench(const std::string& camera_id = "camera", bool subscribe_ros_topics = true) {
    CaptureSettings settings;
    settings.camera_id = camera_id;
    adapter = std::make_unique<CameraCaptureAdapter>(service, settings,
                                                     std::make_unique<SimSource>(service, topics::kSimRgbd, 4));
    const CameraTopics t = CameraTopics::for_camera(camera_id);
    subs.push_back(test.subscribe<proxfusion_msgs::msg::PlainRgbdFrame>(t.frame, qos::kFrames, [this](const auto& m) {
      got.frames.push_back(std::make_shared<proxfusion_msgs::msg::PlainRgbdFrame>(m));
    }));
    sim = test.advertise<RgbdFrame>(topics::kSimRgbd, qos::kSensorLarge);
    raw_extrinsics = test.advertise<geometry_msgs::msg::TransformStamped>("rt/artag/extrinsics", qos::kLatched);
    corrected_extrinsics =
        test.advertise<geometry_msgs::msg::TransformStamped>("rt/calibration/extrinsics", qos::kLatched);
    if (!subscribe_ros_topics) return;
    subs.push_back(test.subscribe<sensor_msgs::msg::Image>(t.color, qos::kSensorLarge,
                                                           [this](const auto& m) { got.colors.push_back(m); }));
    subs.push_back(test.subscribe<sensor_msgs::msg::Image>(t.depth, qos::kSensorLarge,
                                                           [this](const auto& m) { got.depths.push_back(m); }));
    subs.push_back(test.subscribe<sensor_msgs::msg::CameraInfo>(t.camera_info, qos::kLatched,
                                                                [this](const auto& m) { got.infos.push_back(m); }));
    subs.push_back(test.subscribe<sensor_msgs::msg::PointCloud2>(t.points, qos::kSensorLarge,
                                                                 [this](const auto& m) { got.clouds.push_back(m); }));
  }
  bool spin_until(const std::function<bool()>& done) { return executor.spin_until(done, 2s); }

  FakeBus bus;
  Executor executor;
  Diagnostics service_diagnostics, test_diagnostics;
  FakeNode service{bus, executor, service_diagnostics};
  FakeNode test{bus, executor, test_diagnostics};
  std::unique_ptr<CameraCaptureAdapter> adapter;
  std::vector<Subscription> subs;
  Publisher<RgbdFrame> sim;
  Publisher<geometry_msgs::msg::TransformStamped> raw_extrinsics, corrected_extrinsics;
  Received got;
};

TEST(CameraCaptureAdapter, PublishesImagesInfoAndPointsWithOneStampAndFrameId) {
  Bench b;
  const StampNs stamp = 1'700'000'000'123'456'789;
  b.sim.publish(make_frame(64, 48, stamp));
  ASSERT_TRUE(b.spin_until([&] { return b.got.clouds.size() == 1 && b.got.infos.size() == 1; }));
  ASSERT_EQ(b.got.colors.size(), 1u);
  ASSERT_EQ(b.got.depths.size(), 1u);
  for (const std_msgs::msg::Header* h :
       {&b.got.colors[0].header(), &b.got.depths[0].header(), &b.got.infos[0].header(), &b.got.clouds[0].header()}) {
    EXPECT_EQ(msgs::to_stamp(h->stamp()), stamp);
    EXPECT_EQ(h->frame_id(), "camera_color_optical_frame");
  }
  EXPECT_EQ(b.got.colors[0].encoding(), "rgb8");
  EXPECT_EQ(msgs::validate_image(b.got.colors[0]), "");
  EXPECT_EQ(b.got.depths[0].encoding(), "16UC1");
  EXPECT_EQ(b.got.infos[0].k()[0], 570.3);
  EXPECT_EQ(b.got.infos[0].p()[10], 1.0);

  const auto& cloud = b.got.clouds[0];
  const char* required[] = {"x", "y", "z", "rgb", nullptr};
  EXPECT_EQ(msgs::validate_point_cloud(cloud, required), "");
  EXPECT_EQ(cloud.width(), 64u);
  EXPECT_EQ(cloud.height(), 48u);
  EXPECT_EQ(cloud.point_step(), 16u);
  EXPECT_FALSE(cloud.is_dense());
  EXPECT_EQ(msgs::field_offset(cloud, "rgb"), 12);
  float p0[4], p1[4];
  std::memcpy(p0, cloud.data().data(), 16);
  std::memcpy(p1, cloud.data().data() + 16, 16);
  EXPECT_TRUE(std::isnan(p0[0]) && std::isnan(p0[2]));  // no return at pixel 0
  EXPECT_FLOAT_EQ(p1[2], 1.0f);
  uint32_t rgb;
  std::memcpy(&rgb, &p1[3], 4);
  EXPECT_EQ(rgb, 0x000B1621u);
  EXPECT_EQ(b.service_diagnostics.value("frames/published"), 1u);
}

TEST(CameraCaptureAdapter, ACameraIdNamespacesTopicsAndFrames) {
  const CameraTopics t = CameraTopics::for_camera("camera");
  EXPECT_EQ(t.color, topics::kColorImage);
  EXPECT_EQ(t.depth, topics::kDepthImage);
  EXPECT_EQ(t.camera_info, topics::kCameraInfo);
  EXPECT_EQ(t.points, topics::kPoints);
  Bench b("cam1");
  EXPECT_EQ(b.adapter->topics().points, "rt/cam1/points");
  b.sim.publish(make_frame(8, 6, 5));
  ASSERT_TRUE(b.spin_until([&] { return b.got.clouds.size() == 1; }));
  EXPECT_EQ(b.got.clouds[0].header().frame_id(), "cam1_color_optical_frame");
  EXPECT_EQ(validate_camera_id("cam1"), "");
  EXPECT_NE(validate_camera_id("cam/1"), "");
  EXPECT_NE(validate_camera_id("1cam"), "");
}

TEST(CameraCaptureAdapter, MalformedFramesAreDroppedAndCountedAndTheNextGoodOneIsPublished) {
  Bench b;
  std::vector<RgbdFrame> bad;
  RgbdFrame short_depth = make_frame(16, 12, 1);
  short_depth.depth().data().resize(10);  // data shorter than step * height
  bad.push_back(short_depth);
  RgbdFrame other_size = make_frame(16, 12, 2);
  other_size.camera_info().width(20);  // images do not match camera_info
  bad.push_back(other_size);
  RgbdFrame unknown_encoding = make_frame(16, 12, 3);
  unknown_encoding.color().encoding("yuv422_weird");
  bad.push_back(unknown_encoding);
  RgbdFrame float_depth = make_frame(16, 12, 4);
  float_depth.depth().encoding("mono8");  // a known encoding, but not millimetres
  float_depth.depth().step(16);
  float_depth.depth().data().resize(16 * 12);
  bad.push_back(float_depth);
  RgbdFrame zero_intrinsics = make_frame(16, 12, 5);
  zero_intrinsics.camera_info().k({0.0, 0.0, 7.5, 0.0, 0.0, 5.5, 0.0, 0.0, 1.0});
  bad.push_back(zero_intrinsics);
  uint64_t expected = 0;
  for (const RgbdFrame& frame : bad) {
    EXPECT_NE(check_rgbd_frame(frame), "");
    b.sim.publish(frame);
    ++expected;
    EXPECT_TRUE(b.spin_until([&] { return b.service_diagnostics.value("malformed/rt/sim/camera/rgbd") == expected; }))
        << check_rgbd_frame(frame);
  }
  b.sim.publish(make_frame(16, 12, 6));
  ASSERT_TRUE(b.spin_until([&] { return b.got.clouds.size() == 1; }));
  EXPECT_EQ(b.service_diagnostics.value("malformed/rt/sim/camera/rgbd"), 5u);
  EXPECT_EQ(msgs::to_stamp(b.got.clouds[0].header().stamp()), 6);
  EXPECT_EQ(b.got.colors.size(), 1u);
}

TEST(CameraCaptureAdapter, Bgr8ColourIsPublishedAsRgb8) {
  Bench b;
  RgbdFrame frame = make_frame(4, 2, 1);
  frame.color().encoding("bgr8");
  b.sim.publish(frame);
  ASSERT_TRUE(b.spin_until([&] { return b.got.colors.size() == 1; }));
  EXPECT_EQ(b.got.colors[0].encoding(), "rgb8");
  EXPECT_EQ(b.got.colors[0].data()[0], 33);
  EXPECT_EQ(b.got.colors[0].data()[2], 11);
}

TEST(CameraCaptureAdapter, CameraInfoIsLatchedForALateSubscriber) {
  Bench b;
  b.sim.publish(make_frame(8, 6, 77));
  ASSERT_TRUE(b.spin_until([&] { return b.got.infos.size() == 1; }));
  std::vector<sensor_msgs::msg::CameraInfo> late;
  auto sub = b.test.subscribe<sensor_msgs::msg::CameraInfo>(topics::kCameraInfo, qos::kLatched,
                                                            [&](const auto& m) { late.push_back(m); });
  ASSERT_TRUE(b.spin_until([&] { return late.size() == 1; }));
  EXPECT_EQ(msgs::to_stamp(late[0].header().stamp()), 77);
}

TEST(CameraCaptureAdapter, PointsOnlyFramesPublishOnlyTheCloud) {
  Bench b;
  SourceFrame frame;
  frame.stamp = 9;
  frame.points.width = 3;
  frame.points.height = 1;
  frame.points.is_dense = true;
  frame.points.data.assign(3 * kPointStep, 0);
  b.adapter->publish(frame);
  ASSERT_TRUE(b.spin_until([&] { return b.got.clouds.size() == 1; }));
  EXPECT_TRUE(b.got.clouds[0].is_dense());
  EXPECT_EQ(b.got.clouds[0].width(), 3u);
  EXPECT_TRUE(b.got.colors.empty());
}

TEST(CameraCaptureAdapter, ThePlainFrameCarriesTheImagesIntrinsicsAndExtrinsicsInUse) {
  Bench b;
  b.sim.publish(make_frame(64, 48, 1'700'000'000'123'456'789));
  ASSERT_TRUE(b.spin_until([&] { return b.got.frames.size() == 1; }));
  {
    const auto& f = *b.got.frames[0];
    EXPECT_EQ(msgs::validate_plain_frame(f), "");
    EXPECT_EQ(f.width(), 64u);
    EXPECT_EQ(f.height(), 48u);
    EXPECT_FLOAT_EQ(f.fx(), 570.3f);
    EXPECT_FLOAT_EQ(f.cx(), 31.5f);
    EXPECT_FLOAT_EQ(f.depth_scale_m(), 0.001f);
    EXPECT_EQ(f.stamp_sec(), 1'700'000'000);
    EXPECT_EQ(f.stamp_nanosec(), 123'456'789u);
    EXPECT_EQ(msgs::text_of(f.frame_id()), "camera_color_optical_frame");
    EXPECT_EQ(f.depth()[0], 0);  // no return at pixel 0
    EXPECT_EQ(f.depth()[1], 1000);
    EXPECT_EQ(f.depth()[64 * 48 - 1], 1000);
    EXPECT_EQ(f.color()[0], 11);
    EXPECT_EQ(f.color()[2], 33);
    EXPECT_EQ(f.extrinsics_source(), proxfusion_msgs::msg::DetectedObjectArray_Constants::EXTRINSICS_NONE);
    EXPECT_EQ(msgs::text_of(f.extrinsics_parent_frame()), "");
  }
  // The fake transport lends nothing: the sample was a heap copy.
  EXPECT_EQ(b.service_diagnostics.value("frames/plain_copied"), 1u);

  // The AR tag's extrinsics, then the corrected ones (which win), then another camera's (ignored).
  const Isometry3 raw = make_pose(Vector3(0.1, 0.2, 0.9), Quaternion(Eigen::AngleAxisd(0.3, Vector3::UnitX())));
  const Isometry3 corrected = make_pose(Vector3(0.1, 0.25, 0.9), Quaternion::Identity());
  b.raw_extrinsics.publish(msgs::to_transform_stamped(raw, 1, "base", "camera_color_optical_frame"));
  b.executor.spin_until([] { return false; }, 50ms);
  b.sim.publish(make_frame(64, 48, 2));
  ASSERT_TRUE(b.spin_until([&] { return b.got.frames.size() == 2; }));
  EXPECT_EQ(b.got.frames[1]->extrinsics_source(), proxfusion_msgs::msg::DetectedObjectArray_Constants::EXTRINSICS_RAW);
  EXPECT_EQ(msgs::text_of(b.got.frames[1]->extrinsics_parent_frame()), "base");
  EXPECT_FLOAT_EQ(b.got.frames[1]->extrinsics_translation_m()[2], 0.9f);
  EXPECT_NEAR(b.got.frames[1]->extrinsics_rotation_xyzw()[0], std::sin(0.15), 1e-6);
  b.corrected_extrinsics.publish(msgs::to_transform_stamped(corrected, 2, "base", "camera_color_optical_frame"));
  b.raw_extrinsics.publish(msgs::to_transform_stamped(raw, 3, "base", "cam1_color_optical_frame"));
  b.executor.spin_until([] { return false; }, 50ms);
  b.sim.publish(make_frame(64, 48, 3));
  ASSERT_TRUE(b.spin_until([&] { return b.got.frames.size() == 3; }));
  EXPECT_EQ(b.got.frames[2]->extrinsics_source(),
            proxfusion_msgs::msg::DetectedObjectArray_Constants::EXTRINSICS_CORRECTED);
  EXPECT_FLOAT_EQ(b.got.frames[2]->extrinsics_translation_m()[1], 0.25f);
  EXPECT_FLOAT_EQ(b.got.frames[2]->extrinsics_rotation_xyzw()[3], 1.0f);
}

TEST(CameraCaptureAdapter, RosImagesAndPointsAreBuiltOnlyWhileSomeoneReadsThem) {
  Bench b("camera", /*subscribe_ros_topics=*/false);
  b.sim.publish(make_frame(16, 12, 1));
  ASSERT_TRUE(b.spin_until([&] { return b.got.frames.size() == 1; }));
  EXPECT_EQ(b.service_diagnostics.value("frames/published"), 1u);
  // A reader of the cloud joins: the next frame's cloud reaches it.
  std::vector<sensor_msgs::msg::PointCloud2> clouds;
  auto sub = b.test.subscribe<sensor_msgs::msg::PointCloud2>(topics::kPoints, qos::kSensorLarge,
                                                             [&](const auto& m) { clouds.push_back(m); });
  b.sim.publish(make_frame(16, 12, 2));
  ASSERT_TRUE(b.spin_until([&] { return clouds.size() == 1; }));
  EXPECT_EQ(msgs::to_stamp(clouds[0].header().stamp()), 2);
}

TEST(CameraCaptureAdapter, AFrameLargerThanThePlainTypeStillGoesOutOnTheRosTopics) {
  Bench b;
  b.sim.publish(make_frame(800, 600, 1));
  ASSERT_TRUE(b.spin_until([&] { return b.got.clouds.size() == 1; }));
  EXPECT_EQ(b.got.frames.size(), 0u);
  EXPECT_EQ(b.service_diagnostics.value("frames/too_large_for_plain_frame"), 1u);
  EXPECT_EQ(b.got.colors.size(), 1u);
}

}  // namespace
}  // namespace proxfusion::camera_capture
