// The exploration adapter on the in-process transport, with no robot: goals reach the registry by
// their behaviour id, bad requests are rejected with the behaviour's reason before anything
// moves, a goal whose robot never answers ends TIMED_OUT with what it waited for, and a second
// goal meanwhile gets BUSY.
#include "proxfusion/exploration/exploration_service.h"

#include <gtest/gtest.h>

#include <map>
#include <mutex>

#include "proxfusion/transport/fake_node.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::exploration {
namespace {

using namespace std::chrono_literals;
namespace ids = proxfusion_msgs::msg;

struct Fixture {
  FakeBus bus;
  Executor executor;
  Diagnostics service_diagnostics, test_diagnostics;
  FakeNode service_node{bus, executor, service_diagnostics};
  FakeNode test{bus, executor, test_diagnostics};
  pb::ExplorationConfig config;
  std::unique_ptr<ConfigFile> file;
  std::unique_ptr<ServiceContext> context;
  std::unique_ptr<ExplorationService> service;
  Publisher<ids::ExplorationGoal> goals = test.advertise<ids::ExplorationGoal>("rt/exploration/goal", qos::kCommand);
  std::map<std::string, ids::ExplorationResult> results;
  Subscription result_sub = test.subscribe<ids::ExplorationResult>(
      "rt/exploration/result", qos::kCommand, [this](const ids::ExplorationResult& r) { results[r.goal_id()] = r; });
  // The arm driver's command reader, so that commands are sent (and never answered).
  Subscription arm_sub =
      test.subscribe<ids::ArmCommand>("rt/robot/arm/command", qos::kCommand, [](const ids::ArmCommand&) {});

  Fixture() {
    file = std::make_unique<ConfigFile>(ConfigFile::parse("motion_timeout_s: 0.3\n", "exploration.textproto", &config));
    context = std::make_unique<ServiceContext>(ServiceContext{"exploration", "test", "exploration.textproto", executor,
                                                              service_diagnostics, service_node, *file});
    service = std::make_unique<ExplorationService>(*context, config);
  }
  ~Fixture() { service.reset(); }

  void send(const std::string& id, const std::string& behaviour, double size = 0.025) {
    ids::ExplorationGoal goal;
    goal.goal_id(id);
    goal.behavior(behaviour);
    goal.estimate().x(0.5);
    goal.object_size(size);
    goals.publish(goal);
  }
  const ids::ExplorationResult* wait_result(const std::string& id, std::chrono::milliseconds timeout = 3s) {
    executor.spin_until([&] { return results.count(id) > 0; }, timeout);
    return results.count(id) ? &results[id] : nullptr;
  }
};

TEST(ExplorationService, AnUnknownBehaviourOrABadRequestIsRejectedWithTheReason) {
  Fixture f;
  f.send("g/s/1", "juggle");
  const auto* unknown = f.wait_result("g/s/1");
  ASSERT_TRUE(unknown);
  EXPECT_EQ(unknown->status(), ids::GoalStatus_Constants::REJECTED);
  EXPECT_EQ(unknown->message(),
            "unknown behaviour 'juggle' (known: find_handle, find_object_centroid, grasp_and_turn, scan_object, "
            "search_region)");
  f.send("g/s/2", "find_object_centroid", 0.5);
  const auto* bad = f.wait_result("g/s/2");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status(), ids::GoalStatus_Constants::REJECTED);
  EXPECT_EQ(bad->message(), "object size must be in (0, 0.2) m");
  f.send("g/s/3", "grasp_and_turn");
  const auto* no_axis = f.wait_result("g/s/3");
  ASSERT_TRUE(no_axis);
  EXPECT_EQ(no_axis->status(), ids::GoalStatus_Constants::REJECTED);
  EXPECT_EQ(no_axis->message(), "parameter 'axis_x' is missing");
}

TEST(ExplorationService, AGoalWhoseRobotNeverAnswersTimesOutAndAnotherMeanwhileIsBusy) {
  Fixture f;
  f.send("g/s/1", "find_object_centroid");
  f.send("g/s/2", "find_handle");
  const auto* busy = f.wait_result("g/s/2");
  ASSERT_TRUE(busy);
  EXPECT_EQ(busy->status(), ids::GoalStatus_Constants::BUSY);
  const auto* timed_out = f.wait_result("g/s/1", 5s);
  ASSERT_TRUE(timed_out);
  EXPECT_EQ(timed_out->status(), ids::GoalStatus_Constants::TIMED_OUT);
  EXPECT_EQ(timed_out->behavior(), "find_object_centroid");
  EXPECT_NE(timed_out->message().find("timed out waiting for"), std::string::npos) << timed_out->message();
  // The same id again: the remembered result, not a second run.
  f.results.clear();
  f.send("g/s/1", "find_object_centroid");
  const auto* replay = f.wait_result("g/s/1");
  ASSERT_TRUE(replay);
  EXPECT_EQ(replay->status(), ids::GoalStatus_Constants::TIMED_OUT);
  EXPECT_EQ(f.service_diagnostics.value("goals/repeated"), 1u);
}

}  // namespace
}  // namespace proxfusion::exploration
