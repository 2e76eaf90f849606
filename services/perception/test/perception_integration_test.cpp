// The real perception executable over loopback DDS: this test process plays camera_capture and
// artag_extrinsics (synthetic clouds, the camera's true pose as the raw extrinsics) and checks
// what a consumer sees: objects in the base frame, the table plane for a late joiner, a 30 Hz
// stream with its dropped frames counted, bad clouds counted, a missing library refused.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <map>

#include "proxfusion/testing/test_system.h"
#include "proxfusion/transport/qos.h"
#include "proxfusion/transport/service_main.h"
#include "support/cloud_msg.h"
#include "support/synthetic_scene.h"

namespace proxfusion::perception {
namespace {

using namespace std::chrono_literals;
using proxfusion::testing::TestSystem;
using proxfusion_msgs::msg::DetectedObjectArray;

struct Scene {
  perception::testing::SyntheticScene scene;
  std::vector<Vector3> cubes;
  sensor_msgs::msg::PointCloud2 cloud;
};

const Scene& cube_scene() {
  static const Scene s = [] {
    Scene out;
    out.scene = perception::testing::tabletop_scene(5);
    out.cubes = perception::testing::add_cubes(&out.scene, 3, 5);
    out.cloud = perception::testing::to_point_cloud2(perception::testing::render(out.scene).cloud, 0);
    return out;
  }();
  return s;
}

std::string overrides() {
  return std::string("model_library: \"") + PERCEPTION_MODELS_FILE +
         "\"\nservice { heartbeat_period_s: 0.2 }\n"
         "camera_input: POINTS\n";  // the ROS-driver input: these tests feed PointCloud2
}

// The service's counters, from its heartbeats.
struct Counters {
  std::map<std::string, uint64_t> values;
  uint64_t heartbeats = 0;
  Subscription subscription;
  Counters(TestSystem& system) {
    subscription = system.node().subscribe<proxfusion_msgs::msg::ServiceDiagnostics>(
        kDiagnosticsTopic, qos::kLatched, [this](const proxfusion_msgs::msg::ServiceDiagnostics& d) {
          if (d.service() != "perception") return;
          for (const auto& c : d.counters()) values[c.name()] = c.value();
          ++heartbeats;
        });
  }
  uint64_t operator[](const std::string& name) { return values[name]; }
};

TEST(PerceptionService, ObjectsArriveInTheBaseFrameAndALateJoinerGetsTheTable) {
  TestSystem system("perception_objects");
  system.start_service("perception", "perception", "perception.textproto", overrides());
  const Scene& s = cube_scene();
  auto extrinsics = system.node().advertise<geometry_msgs::msg::TransformStamped>("rt/artag/extrinsics", qos::kLatched);
  auto points = system.node().advertise<sensor_msgs::msg::PointCloud2>("rt/camera/points", qos::kSensorLarge);
  std::vector<DetectedObjectArray> received;
  auto objects = system.node().subscribe<DetectedObjectArray>(
      "rt/perception/objects", qos::kState, [&](const DetectedObjectArray& m) { received.push_back(m); });
  extrinsics.publish(
      msgs::to_transform_stamped(s.scene.X_WorldCamera, kNsPerSecond, "base", "camera_color_optical_frame"));
  ASSERT_TRUE(
      system.wait_for([&] { return points.matched_subscribers() > 0 && objects.matched_publishers() > 0; }, 30s))
      << system.logs();

  // Clouds until objects come back (best effort: a cloud may be lost; the extrinsics are latched).
  StampNs stamp = 2 * kNsPerSecond;
  sensor_msgs::msg::PointCloud2 cloud = s.cloud;
  const bool got = system.wait_for(
      [&] {
        if (!received.empty() && received.back().header().frame_id() == "base") return true;
        cloud.header().stamp(msgs::to_time(stamp += kNsPerSecond / 10));
        points.publish(cloud);
        system.wait_for([&] { return !received.empty(); }, 100ms);
        return !received.empty() && received.back().header().frame_id() == "base";
      },
      60s);
  ASSERT_TRUE(got) << system.logs();
  const DetectedObjectArray& msg = received.back();
  EXPECT_EQ(msg.extrinsics_source(), proxfusion_msgs::msg::DetectedObjectArray_Constants::EXTRINSICS_RAW);
  ASSERT_EQ(msg.objects().size(), s.cubes.size());
  for (const Vector3& truth : s.cubes) {
    double best = 1e9;
    for (const auto& o : msg.objects()) best = std::min(best, (msgs::to_eigen(o.centroid()) - truth).norm());
    EXPECT_LT(best, 0.02) << truth.transpose();
  }

  std::vector<proxfusion_msgs::msg::TablePlane> planes;
  auto late = system.node().subscribe<proxfusion_msgs::msg::TablePlane>(
      "rt/perception/table", qos::kLatched, [&](const proxfusion_msgs::msg::TablePlane& p) { planes.push_back(p); });
  ASSERT_TRUE(system.wait_for([&] { return !planes.empty(); }, 20s)) << system.logs();
  EXPECT_EQ(planes.back().header().frame_id(), "base");
  EXPECT_NEAR(planes.back().coefficients()[2], 1.0, 0.002);
  EXPECT_NEAR(planes.back().coefficients()[3], 0.0, 0.003);
}

TEST(PerceptionService, KeepsUpWithA30HzStreamCountsDropsAndBadClouds) {
  TestSystem system("perception_stream");
  system.start_service("perception", "perception", "perception.textproto", overrides());
  Counters counters(system);
  const Scene& s = cube_scene();
  auto points = system.node().advertise<sensor_msgs::msg::PointCloud2>("rt/camera/points", qos::kSensorLarge);
  size_t received = 0;
  auto objects = system.node().subscribe<DetectedObjectArray>("rt/perception/objects", qos::kState,
                                                              [&](const DetectedObjectArray&) { ++received; });
  ASSERT_TRUE(
      system.wait_for([&] { return points.matched_subscribers() > 0 && objects.matched_publishers() > 0; }, 30s))
      << system.logs();

  sensor_msgs::msg::PointCloud2 bad = s.cloud;
  bad.data().resize(bad.data().size() / 2);  // half a cloud
  points.publish(bad);
  ASSERT_TRUE(system.wait_for([&] { return counters["malformed/rt/camera/points"] >= 1; }, 20s)) << system.logs();

  // 90 clouds at 30 Hz of message time, paced at 30 Hz of wall time.
  constexpr int kFrames = 90;
  sensor_msgs::msg::PointCloud2 cloud = s.cloud;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < kFrames; ++i) {
    cloud.header().stamp(msgs::to_time(10 * kNsPerSecond + i * kNsPerSecond / 30));
    points.publish(cloud);
    const auto next = start + std::chrono::nanoseconds(static_cast<int64_t>(i + 1) * kNsPerSecond / 30);
    system.wait_for([&] { return std::chrono::steady_clock::now() >= next; }, 100ms);
  }
  // Settled: every cloud the service got is either processed or dropped for a newer one.
  uint64_t settled = 0;
  system.wait_for(
      [&] {
        const uint64_t now = counters["frames/processed"] + counters["dropped/rt/camera/points"];
        const bool same = now == settled && now > 0;
        settled = now;
        return same && received >= counters["frames/processed"];
      },
      20s);
  const uint64_t beats = counters.heartbeats;
  system.wait_for([&] { return counters.heartbeats >= beats + 2; }, 10s);  // counters as of now
  const uint64_t processed = counters["frames/processed"], dropped = counters["dropped/rt/camera/points"];
  std::printf(
      "30 Hz stream over loopback DDS: sent %d, processed %llu, dropped for a newer cloud %llu, lost in transport "
      "%lld, "
      "objects messages %zu; mean processing %.1f ms\n",
      kFrames, static_cast<unsigned long long>(processed), static_cast<unsigned long long>(dropped),
      static_cast<long long>(kFrames) - static_cast<long long>(processed + dropped), received,
      processed ? counters["timing/total_us"] / 1000.0 / static_cast<double>(processed) : 0.0);
  EXPECT_GE(processed, static_cast<uint64_t>(kFrames / 3));
  EXPECT_LE(processed + dropped, static_cast<uint64_t>(kFrames));
  EXPECT_EQ(counters["malformed/rt/camera/points"], 1u);
  EXPECT_TRUE(system.process("perception").running());
}

TEST(PerceptionService, AMissingModelLibraryIsAStartUpError) {
  TestSystem system("perception_no_library");
  auto& service = system.start_service("perception", "perception", "perception.textproto",
                                       "model_library: \"/nonexistent/perception_models.pb\"\n");
  ASSERT_TRUE(service.wait_for_exit(20s));
  EXPECT_EQ(service.exit_code(), 2);
  std::ifstream log(system.log_dir() + "/perception.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("model_library"), std::string::npos) << text;
  EXPECT_NE(text.find("build-models"), std::string::npos) << text;
}

}  // namespace
}  // namespace proxfusion::perception
