#include "proxfusion/robot_sim/sim_service.h"

#include <gtest/gtest.h>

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

  explicit Fixture(const std::string& extra = "") {
    file = std::make_unique<ConfigFile>(ConfigFile::parse(
        "scene: \"../scenes/cubes.textproto\"\ncamera_enabled: false\n" + extra, "robot_sim.textproto", &config));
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
  EXPECT_LT(wall, simulated / 2) << "FAST mode should outrun the wall clock";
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

}  // namespace
}  // namespace proxfusion::sim
