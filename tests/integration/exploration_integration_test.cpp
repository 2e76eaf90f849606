// Algorithm 1 over loopback DDS with the real services: robot_sim (fingers, arm, gripper),
// finger_sensing (Equation 1, contact from the inflection, sensor poses) and exploration
// (find_object_centroid). The test sends goals like the coordinator does and checks the centroids
// against the simulator's ground truth, that no cube moved, and that cancel works.
#include <gtest/gtest.h>

#include <map>
#include <optional>

#include "proxfusion/msgs/convert.h"
#include "proxfusion/testing/test_system.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion {
namespace {

using namespace std::chrono_literals;
namespace ids = proxfusion_msgs::msg;

struct Chain {
  testing::TestSystem system;
  std::optional<ids::SimGroundTruth> truth;
  std::map<std::string, ids::ExplorationResult> results;
  std::vector<ids::ExplorationFeedback> feedback;
  Subscription truth_sub, result_sub, feedback_sub;
  Publisher<ids::ExplorationGoal> goals;
  Publisher<ids::ExplorationCancel> cancels;

  explicit Chain(const std::string& name) : system(name) {
    system.start_service("robot_sim", "robot_sim", "robot_sim.textproto", "camera_enabled: false\nseed: 3\n");
    system.start_service("finger_sensing", "finger_sensing", "finger_sensing.textproto");
    system.start_service("exploration", "exploration", "exploration.textproto");
    auto& node = system.node();
    truth_sub = node.subscribe<ids::SimGroundTruth>("rt/sim/ground_truth", qos::kLatched,
                                                    [this](const ids::SimGroundTruth& t) { truth = t; });
    result_sub = node.subscribe<ids::ExplorationResult>(
        "rt/exploration/result", qos::kCommand, [this](const ids::ExplorationResult& r) { results[r.goal_id()] = r; });
    feedback_sub = node.subscribe<ids::ExplorationFeedback>(
        "rt/exploration/feedback", qos::kCommand, [this](const ids::ExplorationFeedback& f) { feedback.push_back(f); },
        SubscribeOptions{4096});
    goals = node.advertise<ids::ExplorationGoal>("rt/exploration/goal", qos::kCommand);
    cancels = node.advertise<ids::ExplorationCancel>("rt/exploration/cancel", qos::kCommand);
  }

  bool ready() {
    return system.wait_for(
        [&] { return truth && goals.matched_subscribers() > 0 && result_sub.matched_publishers() > 0; }, 30s);
  }

  void send(const std::string& id, const Vector3& estimate) {
    ids::ExplorationGoal goal;
    goal.goal_id(id);
    goal.behavior("find_object_centroid");
    goal.estimate(msgs::to_point(estimate));
    goal.object_size(0.025);
    goals.publish(goal);
  }
};

TEST(ExplorationIntegration, FindsCubeCentroidsFromOffsetEstimatesWithoutPushingThem) {
  Chain chain("exploration_chain");
  ASSERT_TRUE(chain.ready()) << chain.system.logs();
  const std::vector<Vector3> offsets = {{0.02, -0.015, 0.008}, {-0.025, 0.01, -0.005}};
  for (size_t k = 0; k < offsets.size(); ++k) {
    const auto& cube = chain.truth->objects()[k];
    const Vector3 truth = msgs::to_eigen(cube.centroid());
    const std::string id = "it-" + std::to_string(k);
    chain.send(id, truth + offsets[k]);
    ASSERT_TRUE(chain.system.wait_for([&] { return chain.results.count(id) > 0; }, 120s)) << chain.system.logs();
    const auto& result = chain.results[id];
    ASSERT_EQ(result.status(), ids::GoalStatus_Constants::SUCCEEDED) << result.message() << "\n" << chain.system.logs();
    ASSERT_EQ(result.points().size(), 1u);
    ASSERT_EQ(result.points()[0].name(), "centroid");
    const Vector3 found = msgs::to_eigen(result.points()[0].point());
    std::cout << cube.id() << ": touched centroid error " << 1000 * (found - truth).norm() << " mm ("
              << (found - truth).transpose() * 1000 << ") after " << result.attempts() << " attempt(s), "
              << result.duration() << " s of robot time\n";
    EXPECT_LT((found - truth).norm(), 0.003);
    EXPECT_EQ(result.contact_points().size(), 4u);
  }
  // Ground truth of after the searches: nothing pushed, no collision.
  const auto before = msgs::to_stamp(chain.truth->header().stamp());
  ASSERT_TRUE(chain.system.wait_for([&] { return msgs::to_stamp(chain.truth->header().stamp()) > before; }, 10s));
  for (const auto& o : chain.truth->objects()) EXPECT_FALSE(o.disturbed()) << o.id() << " moved " << o.displacement();
  EXPECT_EQ(chain.truth->collisions(), 0u);
}

TEST(ExplorationIntegration, ACancelledGoalEndsCanceledAndTheNextGoalRuns) {
  Chain chain("exploration_cancel");
  ASSERT_TRUE(chain.ready()) << chain.system.logs();
  const Vector3 truth = msgs::to_eigen(chain.truth->objects()[0].centroid());
  chain.send("to-cancel", truth);
  ASSERT_TRUE(chain.system.wait_for(
      [&] {
        for (const auto& f : chain.feedback) {
          if (f.goal_id() == "to-cancel" && f.phase() == "find_line") return true;
        }
        return false;
      },
      60s))
      << chain.system.logs();
  ids::ExplorationCancel cancel;
  cancel.goal_id("to-cancel");
  chain.cancels.publish(cancel);
  ASSERT_TRUE(chain.system.wait_for([&] { return chain.results.count("to-cancel") > 0; }, 30s)) << chain.system.logs();
  EXPECT_EQ(chain.results["to-cancel"].status(), ids::GoalStatus_Constants::CANCELED);
  chain.send("after", truth);
  ASSERT_TRUE(chain.system.wait_for([&] { return chain.results.count("after") > 0; }, 120s)) << chain.system.logs();
  EXPECT_EQ(chain.results["after"].status(), ids::GoalStatus_Constants::SUCCEEDED) << chain.results["after"].message();
}

TEST(ExplorationIntegration, AnUnknownBehaviourIsRejectedNamingTheKnownOnes) {
  Chain chain("exploration_unknown");
  ASSERT_TRUE(chain.ready()) << chain.system.logs();
  ids::ExplorationGoal goal;
  goal.goal_id("unknown-1");
  goal.behavior("juggle");
  chain.goals.publish(goal);
  ASSERT_TRUE(chain.system.wait_for([&] { return chain.results.count("unknown-1") > 0; }, 20s)) << chain.system.logs();
  const auto& result = chain.results["unknown-1"];
  EXPECT_EQ(result.status(), ids::GoalStatus_Constants::REJECTED);
  EXPECT_NE(result.message().find("unknown behaviour 'juggle'"), std::string::npos) << result.message();
  EXPECT_NE(result.message().find("find_object_centroid"), std::string::npos) << result.message();
}

}  // namespace
}  // namespace proxfusion
