// The camera chain over loopback DDS with the REAL executables: this test plays the simulator
// (RgbdFrame on rt/sim/camera/rgbd with a synthesized wrist-tag image, ArmState on
// rt/robot/arm/state, both in simulated time), camera_capture turns the frames into the camera
// topics, and artag_extrinsics publishes X_BaseCamera. Checked: the extrinsics arrive and are
// right, a late-joining subscriber still gets them, a malformed frame is counted by
// camera_capture without stopping it, and a stalled arm stream is counted by artag_extrinsics
// while the last extrinsics stay.
#include <gtest/gtest.h>

#include <cstring>
#include <map>

#include "proxfusion/artag_extrinsics/testing/cases.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/testing/test_system.h"
#include "proxfusion/topics.h"
#include "proxfusion/transport/qos.h"
#include "proxfusion/transport/service_main.h"

namespace proxfusion {
namespace {

using namespace std::chrono_literals;
using artag_extrinsics::testing::ExtrinsicsCase;
using proxfusion::testing::TestSystem;

proxfusion_msgs::msg::RgbdFrame rgbd_frame(const cv::Mat& rgb, StampNs stamp, uint32_t sequence,
                                           const artag_extrinsics::PinholeCamera& camera) {
  proxfusion_msgs::msg::RgbdFrame frame;
  const auto header = msgs::make_header(stamp, "camera_color_optical_frame");
  frame.header(header);
  frame.sequence_number(sequence);
  sensor_msgs::msg::Image color;
  color.header(header);
  color.width(640);
  color.height(480);
  color.encoding("rgb8");
  color.step(640 * 3);
  color.data().assign(rgb.data, rgb.data + 640 * 480 * 3);
  sensor_msgs::msg::Image depth;
  depth.header(header);
  depth.width(640);
  depth.height(480);
  depth.encoding("16UC1");
  depth.step(640 * 2);
  depth.data().resize(640 * 480 * 2);
  for (size_t i = 0; i < 640 * 480; ++i) {
    const uint16_t mm = (i % 97 == 0) ? 0 : 1000;  // a flat wall at 1 m with a few holes
    std::memcpy(&depth.data()[2 * i], &mm, 2);
  }
  sensor_msgs::msg::CameraInfo info;
  info.header(header);
  info.width(640);
  info.height(480);
  info.k({camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0});
  frame.color(color);
  frame.depth(depth);
  frame.camera_info(info);
  return frame;
}

proxfusion_msgs::msg::ArmState arm_state(StampNs stamp, const Isometry3& X_BaseWrist) {
  proxfusion_msgs::msg::ArmState state;
  state.header(msgs::make_header(stamp, "base"));
  state.wrist_pose(msgs::to_pose(X_BaseWrist));
  state.tool_pose(msgs::to_pose(X_BaseWrist));
  return state;
}

TEST(CameraChain, SimFramesBecomeLatchedExtrinsicsAndBadInputIsCountedWithoutStoppingTheServices) {
  const Isometry3 mount = artag_extrinsics::testing::default_nominal_mounting();
  const ExtrinsicsCase scene = artag_extrinsics::testing::synthetic_extrinsics_case("chain", mount, mount, 16, 31);

  TestSystem system("camera_chain");
  system.start_service("camera_capture", "camera_capture", "camera_capture.textproto",
                       "service { heartbeat_period_s: 0.2 }");
  // This test's synthesized scene mounts the tag on the wrist's +y side (default_nominal_mounting);
  // the shipped config states the simulator's mounting, so tell the service this one.
  system.start_service("artag_extrinsics", "artag_extrinsics", "artag_extrinsics.textproto",
                       "service { heartbeat_period_s: 0.2 }\n"
                       "wrist_to_tag { translation { x: 0.0 y: 0.045 z: -0.04 }\n"
                       "  quaternion { w: 0.7071067811865476 x: -0.7071067811865476 y: 0 z: 0 } }");
  DdsNode& node = system.node();
  auto rgbd_pub = node.advertise<proxfusion_msgs::msg::RgbdFrame>(topics::kSimRgbd, qos::kSensorLarge);
  auto arm_pub = node.advertise<proxfusion_msgs::msg::ArmState>(topics::kArmState, qos::kState);

  std::map<std::string, std::map<std::string, uint64_t>> counters;  // service -> counter -> value
  auto diag_sub = node.subscribe<proxfusion_msgs::msg::ServiceDiagnostics>(
      kDiagnosticsTopic, qos::kLatched, [&](const proxfusion_msgs::msg::ServiceDiagnostics& d) {
        for (const auto& c : d.counters()) counters[d.service()][c.name()] = c.value();
      });
  std::vector<geometry_msgs::msg::TransformStamped> extrinsics;
  auto extrinsics_sub = node.subscribe<geometry_msgs::msg::TransformStamped>(
      topics::kRawExtrinsics, qos::kLatched,
      [&](const geometry_msgs::msg::TransformStamped& t) { extrinsics.push_back(t); });
  size_t detections = 0;
  auto detections_sub = node.subscribe<proxfusion_msgs::msg::TagDetectionArray>(
      topics::kTagDetections, qos::kSensor, [&](const proxfusion_msgs::msg::TagDetectionArray&) { ++detections; });
  size_t clouds = 0;
  auto points_sub = node.subscribe<sensor_msgs::msg::PointCloud2>(
      topics::kPoints, qos::kSensorLarge, [&](const sensor_msgs::msg::PointCloud2&) { ++clouds; });

  ASSERT_TRUE(system.wait_for(
      [&] {
        return rgbd_pub.matched_subscribers() > 0 && arm_pub.matched_subscribers() > 0 &&
               extrinsics_sub.matched_publishers() > 0 && detections_sub.matched_publishers() > 0;
      },
      60s))
      << system.logs();

  // The simulator's part: per frame, the arm states around its stamp, then the frame. The next
  // frame goes out when artag_extrinsics has processed this one (or after 1 s: a best-effort
  // frame may be lost), so a loaded machine drops nothing needlessly.
  uint32_t sequence = 0;
  StampNs stamp = scene.frames.front().stamp;
  const auto play = [&](const artag_extrinsics::testing::ExtrinsicsFrame& f, bool with_arm) {
    stamp += kNsPerSecond / 30;
    if (with_arm) {
      arm_pub.publish(arm_state(stamp - 5'000'000, f.X_BaseWrist));
      arm_pub.publish(arm_state(stamp + 5'000'000, f.X_BaseWrist));
    }
    const size_t before = detections;
    rgbd_pub.publish(rgbd_frame(f.color, stamp, sequence++, scene.camera));
    system.wait_for([&] { return detections > before; }, 1s);
  };
  for (int round = 0; round < 4 && extrinsics.empty(); ++round) {
    for (const auto& f : scene.frames) play(f, true);
  }
  ASSERT_TRUE(system.wait_for([&] { return !extrinsics.empty(); }, 20s))
      << "detections " << detections << " clouds " << clouds << "\n"
      << system.logs();
  const geometry_msgs::msg::TransformStamped first = extrinsics.back();
  EXPECT_EQ(first.header().frame_id(), "base");
  EXPECT_EQ(first.child_frame_id(), "camera_color_optical_frame");
  const PoseDifference error = pose_difference(msgs::to_eigen(first.transform()), scene.X_BaseCamera_true);
  std::printf("extrinsics over DDS after %u frames: error to truth %.1f mm / %.3f deg\n", sequence,
              1000 * error.translation, error.rotation * 180.0 / M_PI);
  EXPECT_LT(error.translation, 0.01);
  EXPECT_LT(error.rotation, 0.5 * M_PI / 180.0);
  EXPECT_GT(clouds, 0u);

  // A subscriber that joins now, in a participant of its own created only now, still receives
  // them (reliable, TRANSIENT_LOCAL).
  DdsOptions late_options = node.options();
  late_options.participant_name = "test/late_joiner";
  Diagnostics late_diagnostics;
  DdsNode late_node(late_options, system.executor(), late_diagnostics);
  std::vector<geometry_msgs::msg::TransformStamped> late;
  auto late_sub = late_node.subscribe<geometry_msgs::msg::TransformStamped>(
      topics::kRawExtrinsics, qos::kLatched, [&](const geometry_msgs::msg::TransformStamped& t) { late.push_back(t); });
  std::vector<proxfusion_msgs::msg::ExtrinsicsQuality> late_quality;
  auto late_quality_sub = late_node.subscribe<proxfusion_msgs::msg::ExtrinsicsQuality>(
      topics::kRawExtrinsicsQuality, qos::kLatched,
      [&](const proxfusion_msgs::msg::ExtrinsicsQuality& q) { late_quality.push_back(q); });
  ASSERT_TRUE(system.wait_for([&] { return !late.empty() && !late_quality.empty(); }, 30s)) << system.logs();
  EXPECT_GE(late_quality.back().frames_used(), 10u);
  EXPECT_EQ(msgs::to_stamp(late.back().header().stamp()), msgs::to_stamp(extrinsics.back().header().stamp()));

  // A malformed frame (depth shorter than its header says): camera_capture counts it and goes on.
  proxfusion_msgs::msg::RgbdFrame bad = rgbd_frame(scene.frames[0].color, stamp + 1, sequence++, scene.camera);
  bad.depth().data().resize(1000);
  rgbd_pub.publish(bad);
  EXPECT_TRUE(system.wait_for([&] { return counters["camera_capture"]["malformed/rt/sim/camera/rgbd"] >= 1; }, 20s))
      << system.logs();
  const size_t clouds_before = clouds;
  play(scene.frames[1], true);
  EXPECT_TRUE(system.wait_for([&] { return clouds > clouds_before; }, 20s)) << system.logs();
  EXPECT_TRUE(system.process("camera_capture").running());

  // The arm stream stalls while images keep coming: counted as stale; the extrinsics stay.
  // (First the update of the frame just played, so nothing is still in flight.)
  ASSERT_TRUE(system.wait_for([&] { return msgs::to_stamp(extrinsics.back().header().stamp()) == stamp; }, 20s))
      << system.logs();
  const StampNs published_stamp = stamp;
  for (int i = 0; i < 12; ++i) play(scene.frames[static_cast<size_t>(i) % scene.frames.size()], false);
  EXPECT_TRUE(system.wait_for([&] { return counters["artag_extrinsics"]["arm_state/stale"] >= 1; }, 20s))
      << system.logs();
  EXPECT_EQ(msgs::to_stamp(extrinsics.back().header().stamp()), published_stamp);
  EXPECT_TRUE(system.process("artag_extrinsics").running());
}

}  // namespace
}  // namespace proxfusion
