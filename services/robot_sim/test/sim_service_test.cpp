#include "proxfusion/robot_sim/sim_service.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include <fstream>

#include "proxfusion/msgs/convert.h"
#include "proxfusion/robot/gripper_model.h"
#include "proxfusion/transport/fake_node.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::sim {
namespace {

using namespace std::chrono_literals;
namespace ids = proxfusion_msgs::msg;

struct Fixture {
  FakeBus bus;
  Executor executor;
  Diagnostics sim_diagnostics, test_diagnostics;
  FakeNode sim_node{bus, executor, sim_diagnostics};
  FakeNode test_node{bus, executor, test_diagnostics};
  pb::RobotSimConfig config;
  std::unique_ptr<ConfigFile> file;
  std::unique_ptr<ServiceContext> context;
  std::unique_ptr<SimService> service;

  explicit Fixture(const std::string& extra = "", const std::string& scene = "../scenes/cubes.textproto") {
    file = std::make_unique<ConfigFile>(
        ConfigFile::parse("scene: \"" + scene + "\"\ncamera_enabled: false\n" + extra, "robot_sim.textproto", &config));
    context = std::make_unique<ServiceContext>(
        ServiceContext{"robot_sim", "test", std::string(PROXFUSION_SOURCE_DIR) + "/deploy/config/robot_sim.textproto",
                       executor, sim_diagnostics, sim_node, *file});
    service = std::make_unique<SimService>(*context, config);
  }
};

TEST(SimService, AnArmCommandCompletesByStateFasterThanTheWallClockInFastMode) {
  Fixture f;
  std::vector<ids::ArmState> states;
  std::vector<ids::FingerRawCounts> counts;
  auto state_sub = f.test_node.subscribe<ids::ArmState>(
      "rt/robot/arm/state", qos::kState, [&](const ids::ArmState& s) { states.push_back(s); },
      SubscribeOptions{100000});
  auto count_sub = f.test_node.subscribe<ids::FingerRawCounts>(
      "rt/sim/finger/counts", qos::kState, [&](const ids::FingerRawCounts& c) { counts.push_back(c); },
      SubscribeOptions{100000});
  auto pub = f.test_node.advertise<ids::ArmCommand>("rt/robot/arm/command", qos::kCommand);
  ids::ArmCommand command;
  command.command_id(42);
  command.target_tool_pose(msgs::to_pose(robot::tool_pose_pointing_down(Vector3(0.5, 0.0, 0.32), 0.0)));
  command.max_linear_speed(0.05);  // 0.42 m at 5 cm/s: 8.4 s of simulated time
  const auto start = std::chrono::steady_clock::now();
  pub.publish(command);
  ASSERT_TRUE(f.executor.spin_until([&] { return !states.empty() && states.back().last_command_id() == 42; }, 20s));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const auto& done = states.back();
  EXPECT_EQ(done.last_result(), ids::ArmState_Constants::RESULT_SUCCEEDED);
  EXPECT_NEAR(done.tool_pose().position().x(), 0.5, 1e-9);
  const double simulated =
      to_seconds(msgs::to_stamp(done.header().stamp()) - msgs::to_stamp(states.front().header().stamp()));
  EXPECT_GT(simulated, 8.0);
  // A speed claim: the sanitizers' builds (tools/sanitize.sh sets PROXFUSION_SANITIZED) run the
  // simulator several times slower, so there it only has to complete.
  if (!std::getenv("PROXFUSION_SANITIZED")) {
    EXPECT_LT(wall, simulated / 2) << "FAST mode should outrun the wall clock";
  }
  // A board sample was taken at the moment the motion completed, with the same stamp.
  bool sample_at_completion = false;
  for (const auto& c : counts)
    sample_at_completion |= msgs::to_stamp(c.header().stamp()) == msgs::to_stamp(done.header().stamp());
  EXPECT_TRUE(sample_at_completion);
  // Stamps only move forward.
  for (size_t i = 1; i < counts.size(); ++i) {
    EXPECT_GE(msgs::to_stamp(counts[i].header().stamp()), msgs::to_stamp(counts[i - 1].header().stamp()));
  }
}

TEST(SimService, AMalformedCommandIsRejectedAndCounted) {
  Fixture f;
  ids::ArmState last;
  auto state_sub = f.test_node.subscribe<ids::ArmState>(
      "rt/robot/arm/state", qos::kState, [&](const ids::ArmState& s) { last = s; }, SubscribeOptions{1000});
  auto pub = f.test_node.advertise<ids::ArmCommand>("rt/robot/arm/command", qos::kCommand);
  ids::ArmCommand command;
  command.command_id(7);
  geometry_msgs::msg::Pose pose;
  pose.orientation().w(0.0);  // not a rotation
  command.target_tool_pose(pose);
  pub.publish(command);
  ASSERT_TRUE(f.executor.spin_until([&] { return last.last_command_id() == 7; }, 5s));
  EXPECT_EQ(last.last_result(), ids::ArmState_Constants::RESULT_REJECTED);
  EXPECT_EQ(f.sim_diagnostics.value("malformed/rt/robot/arm/command"), 1u);
  EXPECT_EQ(f.sim_diagnostics.value("commands/arm_rejected"), 1u);
}

TEST(SimService, ResetStartsANewTrialWithTheSeedAndLateJoinersGetTheTruth) {
  Fixture f;
  auto pub = f.test_node.advertise<ids::SimCommand>("rt/sim/command", qos::kCommand);
  ids::SimCommand reset;
  reset.command_id(1);
  reset.command(ids::SimCommand_Constants::RESET_SCENE);
  reset.seed(5);
  pub.publish(reset);
  f.executor.spin_until([&] { return f.sim_diagnostics.value("resets") == 1; }, 5s);
  ids::SimGroundTruth truth;
  auto sub = f.test_node.subscribe<ids::SimGroundTruth>("rt/sim/ground_truth", qos::kLatched,
                                                        [&](const ids::SimGroundTruth& t) { truth = t; });
  ASSERT_TRUE(f.executor.spin_until([&] { return truth.seed() == 5; }, 5s));
  EXPECT_EQ(truth.trial(), 2u);
  EXPECT_EQ(truth.objects().size(), 7u);
  // A reset to a scene that does not exist keeps the current one and is counted.
  reset.scene("no_such_scene");
  pub.publish(reset);
  ASSERT_TRUE(f.executor.spin_until([&] { return f.sim_diagnostics.value("resets_failed") == 1; }, 5s));
  EXPECT_EQ(f.service->simulation().world().scene_name, "cubes");
}

// The mug's ground truth over the adapter: where its handle is, whether it is held, how much of
// the handle the camera sees, through a grasp, a half turn and the release (by commands, as a
// robot driver's client would send them).
TEST(SimService, GroundTruthFollowsTheMugsHandleThroughAGraspAndATurn) {
  // The mug scene with the mug as placed (no random turn): its handle towards the camera.
  const std::string scene = ::testing::TempDir() + "/mug_unturned.textproto";
  {
    std::ifstream in(std::string(PROXFUSION_SOURCE_DIR) + "/deploy/scenes/mug.textproto");
    std::ofstream out(scene);
    for (std::string line; std::getline(in, line);) {
      if (line.rfind("random_pose", 0) != 0) out << line << "\n";
    }
  }
  Fixture f("", scene);
  ids::SimGroundTruth truth;
  ids::ArmState arm;
  ids::GripperState gripper;
  auto truth_sub = f.test_node.subscribe<ids::SimGroundTruth>(
      "rt/sim/ground_truth", qos::kLatched, [&](const ids::SimGroundTruth& t) { truth = t; }, SubscribeOptions{1000});
  auto arm_sub = f.test_node.subscribe<ids::ArmState>(
      "rt/robot/arm/state", qos::kState, [&](const ids::ArmState& s) { arm = s; }, SubscribeOptions{100000});
  auto gripper_sub = f.test_node.subscribe<ids::GripperState>(
      "rt/robot/gripper/state", qos::kState, [&](const ids::GripperState& s) { gripper = s; },
      SubscribeOptions{100000});
  auto arm_pub = f.test_node.advertise<ids::ArmCommand>("rt/robot/arm/command", qos::kCommand);
  auto gripper_pub = f.test_node.advertise<ids::GripperCommand>("rt/robot/gripper/command", qos::kCommand);
  uint64_t id = 0;
  const auto move = [&](const Vector3& p, double yaw) {
    ids::ArmCommand c;
    c.command_id(++id);
    c.target_tool_pose(msgs::to_pose(robot::tool_pose_pointing_down(p, yaw)));
    c.max_linear_speed(0.05);
    arm_pub.publish(c);
    return f.executor.spin_until([&] { return arm.last_command_id() == id && arm.active_command_id() == 0; }, 20s) &&
           arm.last_result() == ids::ArmState_Constants::RESULT_SUCCEEDED;
  };
  const auto grip = [&](double width) {
    ids::GripperCommand c;
    c.command_id(++id);
    c.width(width);
    c.max_speed(0.05);
    c.stop_on_contact(false);
    gripper_pub.publish(c);
    return f.executor.spin_until([&] { return gripper.last_command_id() == id && !gripper.moving(); }, 20s);
  };
  const auto fresh_truth = [&] {
    const StampNs after = f.service->simulation().now();
    return f.executor.spin_until([&] { return msgs::to_stamp(truth.header().stamp()) >= after; }, 10s);
  };

  Simulation& sim = f.service->simulation();
  ASSERT_TRUE(f.executor.spin_until([&] { return truth.objects().size() == 1; }, 5s));
  ASSERT_EQ(truth.objects().size(), 1u);
  const ids::ObjectTruth o = truth.objects()[0];
  EXPECT_TRUE(o.has_handle());
  EXPECT_FALSE(o.grasped());
  const Vector3 handle0 = msgs::to_eigen(o.handle_center());
  EXPECT_NEAR(handle0.x(), 0.58 + 0.0589, 0.002) << "out along the mug's +x";
  EXPECT_NEAR(handle0.y(), -0.0027, 0.002);
  EXPECT_NEAR(handle0.z(), 0.0417, 0.002);

  // Grasp it (fingers either side of the handle, closing along the mug's y), lift, turn by pi
  // about the axis in 10 degree chords, set down, release.
  const double y = sim.world().objects[0].handle.center().y(), L = sim.world().robot.gripper.finger_length;
  const auto at = [&](double turn, double tip_z) {
    Vector3 p = Vector3(0.58, 0, 0) + rotation_z(turn) * Vector3(0.062, y, 0);
    p.z() = tip_z + L;
    return p;
  };
  ASSERT_TRUE(move(at(0, 0.13), 0.5 * M_PI));
  ASSERT_TRUE(grip(0.06));
  ASSERT_TRUE(move(at(0, 0.015), 0.5 * M_PI));
  ASSERT_TRUE(grip(0.0));
  ASSERT_TRUE(fresh_truth());
  EXPECT_TRUE(truth.objects()[0].grasped());
  for (int k = 0; k <= 18; ++k) ASSERT_TRUE(move(at(k * M_PI / 18, 0.035), 0.5 * M_PI + k * M_PI / 18)) << k;
  ASSERT_TRUE(fresh_truth());
  EXPECT_TRUE(truth.objects()[0].grasped());
  EXPECT_NEAR(msgs::to_eigen(truth.objects()[0].handle_center()).z(), handle0.z() + 0.02, 1e-6) << "carried";
  ASSERT_TRUE(move(at(M_PI, 0.016), 1.5 * M_PI));
  ASSERT_TRUE(grip(0.06));
  ASSERT_TRUE(move(at(M_PI, 0.13), 1.5 * M_PI));
  ASSERT_TRUE(fresh_truth());
  const ids::ObjectTruth after = truth.objects()[0];
  EXPECT_FALSE(after.grasped());
  EXPECT_FALSE(after.disturbed());
  const Vector3 handle1 = msgs::to_eigen(after.handle_center());
  // Half a turn about the axis: the handle now on the mug's far side from the camera.
  EXPECT_NEAR(handle1.x(), 0.58 - 0.0589, 0.002);
  EXPECT_NEAR(handle1.y(), 0.0027, 0.002);
  EXPECT_NEAR(handle1.z(), handle0.z(), 1e-9);
  EXPECT_GT(o.handle_pixels_visible(), 150u) << "facing the camera";
  EXPECT_LT(after.handle_pixels_visible(), 5u) << "hidden behind the body";
}

}  // namespace
}  // namespace proxfusion::sim
