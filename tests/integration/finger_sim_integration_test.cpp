// finger_sensing on the simulator's fingers, over loopback DDS: robot_sim and finger_sensing as
// processes, the test moving the arm. A sensor facing a cube face at a known distance reports it;
// the proximity points of the left finger moved along that face lie on it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <optional>

#include "proxfusion/msgs/convert.h"
#include "proxfusion/msgs/validate.h"
#include "proxfusion/robot/gripper_model.h"
#include "proxfusion/testing/test_system.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion {
namespace {

using namespace std::chrono_literals;
namespace ids = proxfusion_msgs::msg;

// Equation 1 reads a surface of reflectivity r long by log(r) / log(b) cm, b of the calibration
// (~0.29 per cm for the simulated sensors): wood (0.8) by ~1.8 mm.
constexpr double kWoodBias = 0.01 * 0.2231 / 1.2379;

struct Rig {
  testing::TestSystem system{"finger_sim"};
  std::optional<ids::SimGroundTruth> truth;
  std::optional<ids::ArmState> arm;
  std::vector<ids::FingerState> states;
  std::vector<sensor_msgs::msg::PointCloud2> clouds;
  Subscription truth_sub, arm_sub, state_sub, cloud_sub;
  Publisher<ids::ArmCommand> arm_pub;
  Publisher<ids::GripperCommand> gripper_pub;
  uint64_t id = 1;

  Rig() {
    system.start_service("robot_sim", "robot_sim", "robot_sim.textproto", "camera_enabled: false\nseed: 3\n");
    system.start_service("finger_sensing", "finger_sensing", "finger_sensing.textproto");
    auto& node = system.node();
    truth_sub = node.subscribe<ids::SimGroundTruth>("rt/sim/ground_truth", qos::kLatched,
                                                    [this](const ids::SimGroundTruth& t) { truth = t; });
    arm_sub = node.subscribe<ids::ArmState>(
        "rt/robot/arm/state", qos::kState, [this](const ids::ArmState& s) { arm = s; }, SubscribeOptions{4096});
    state_sub = node.subscribe<ids::FingerState>(
        "rt/finger/state", qos::kState, [this](const ids::FingerState& s) { states.push_back(s); },
        SubscribeOptions{4096});
    cloud_sub = node.subscribe<sensor_msgs::msg::PointCloud2>(
        "rt/finger/proximity_points", qos::kSensor,
        [this](const sensor_msgs::msg::PointCloud2& c) { clouds.push_back(c); }, SubscribeOptions{4096});
    arm_pub = node.advertise<ids::ArmCommand>("rt/robot/arm/command", qos::kCommand);
    gripper_pub = node.advertise<ids::GripperCommand>("rt/robot/gripper/command", qos::kCommand);
  }

  bool ready() {
    return system.wait_for(
        [&] {
          return truth && arm && !states.empty() && arm_pub.matched_subscribers() > 0 &&
                 gripper_pub.matched_subscribers() > 0;
        },
        30s);
  }

  // Moves and returns the stamp at which the arm reported the end of the motion.
  StampNs move(const Vector3& p) {
    ids::ArmCommand command;
    command.command_id(++id);
    command.target_tool_pose(msgs::to_pose(robot::tool_pose_pointing_down(p, 0.0)));
    command.max_linear_speed(0.05);
    arm_pub.publish(command);
    const uint64_t mine = id;
    EXPECT_TRUE(system.wait_for(
        [&] { return arm && arm->last_command_id() == mine && arm->active_command_id() != mine; }, 30s));
    EXPECT_EQ(arm->last_result(), ids::ArmState_Constants::RESULT_SUCCEEDED) << arm->fault_message();
    return msgs::to_stamp(arm->header().stamp());
  }

  void open(double width) {
    ids::GripperCommand command;
    command.command_id(++id);
    command.width(width);
    command.stop_on_contact(false);
    gripper_pub.publish(command);
  }

  // The finger states taken at or after `stamp` (the hand still there), at least `count`.
  std::vector<ids::FingerState> states_after(StampNs stamp, size_t count) {
    std::vector<ids::FingerState> out;
    system.wait_for(
        [&] {
          out.clear();
          for (const auto& s : states) {
            if (msgs::to_stamp(s.header().stamp()) >= stamp) out.push_back(s);
          }
          return out.size() >= count;
        },
        10s);
    return out;
  }
};

TEST(FingerSimIntegration, ASensorFacingACubeFaceReportsTheDistanceAndPointsLieOnTheFace) {
  Rig rig;
  ASSERT_TRUE(rig.ready()) << rig.system.logs();
  const Vector3 c = msgs::to_eigen(rig.truth->objects()[0].centroid());
  const double face_x = c.x() - 0.0125;  // the cube's -x face (axis-aligned cubes)
  const double gap = 0.015;              // left pad to the face
  rig.open(0.06);
  const double tool_x = face_x - gap + 0.03;  // left pad at tool x - width / 2
  const double tool_z = 0.005 + 0.100;        // fingertips 5 mm above the table: sensor 6 faces the middle
  rig.move(Vector3(tool_x, c.y(), 0.20));
  const StampNs at_face = rig.move(Vector3(tool_x, c.y(), tool_z));

  const auto samples = rig.states_after(at_face, 20);
  ASSERT_GE(samples.size(), 20u);
  double sum = 0;
  for (const auto& s : samples) {
    ASSERT_TRUE(s.valid()[6]);
    EXPECT_FALSE(s.sai()[6]);
    sum += s.x()[6];
  }
  const double mean = sum / samples.size();
  std::cout << "sensor 6, 15.0 mm from a wooden cube face: Equation 1 reads " << 1000 * mean << " mm over "
            << samples.size() << " samples (reflectivity bias predicted " << 1000 * kWoodBias << " mm)\n";
  EXPECT_NEAR(mean, gap, 0.003);              // within 3 mm of the true distance
  EXPECT_NEAR(mean, gap + kWoodBias, 0.001);  // within 1 mm once the surface's reflectivity is known

  // Move along the face (+y, stop-and-go) and collect the left finger's proximity points.
  rig.clouds.clear();
  for (double dy = -0.008; dy <= 0.008 + 1e-9; dy += 0.002) rig.move(Vector3(tool_x, c.y() + dy, tool_z));
  const StampNs end = rig.move(Vector3(tool_x, c.y() + 0.008, tool_z));
  ASSERT_TRUE(rig.system.wait_for(
      [&] { return !rig.clouds.empty() && msgs::to_stamp(rig.clouds.back().header().stamp()) >= end; }, 10s));
  size_t on_face = 0, total = 0;
  double worst = 0;
  for (const auto& cloud : rig.clouds) {
    ASSERT_EQ(msgs::validate_point_cloud(cloud), "");
    const int ox = msgs::field_offset(cloud, "x"), oy = msgs::field_offset(cloud, "y"),
              oz = msgs::field_offset(cloud, "z");
    const int of = msgs::field_offset(cloud, "finger");
    ASSERT_GE(of, 0);
    for (size_t i = 0; i < static_cast<size_t>(cloud.width()) * cloud.height(); ++i) {
      const uint8_t* p = cloud.data().data() + i * cloud.point_step();
      float x, y, z;
      std::memcpy(&x, p + ox, 4);
      std::memcpy(&y, p + oy, 4);
      std::memcpy(&z, p + oz, 4);
      if (p[of] != 0 || !std::isfinite(x)) continue;  // left finger only
      if (z > 0.025 || z < 0.0) continue;             // what the inner sensors see of the cube's height
      if (std::abs(y - c.y()) > 0.0125) continue;
      ++total;
      const double d = std::abs(x - face_x);
      worst = std::max(worst, d);
      on_face += d < 0.004 ? 1 : 0;
    }
  }
  std::cout << total << " left-finger proximity points in front of the face; worst distance to the face plane "
            << 1000 * worst << " mm\n";
  EXPECT_GT(total, 30u);
  EXPECT_EQ(on_face, total);
  EXPECT_FALSE(rig.truth->objects()[0].disturbed());
}

}  // namespace
}  // namespace proxfusion
