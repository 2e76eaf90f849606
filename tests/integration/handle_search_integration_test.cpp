// Algorithm 2 over loopback DDS with the real services: robot_sim (the YCB mug scene, the wide
// fingers of the handle experiment), finger_sensing (Equation 1, sensor poses) and exploration
// (find_handle, scan_object). The handle must be found where the ground truth has it (the mug
// mesh's +x), from a vision-like estimate, without moving the mug; the scan must go round it.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <optional>

#include "proxfusion/msgs/convert.h"
#include "proxfusion/testing/test_system.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion {
namespace {

using namespace std::chrono_literals;
namespace ids = proxfusion_msgs::msg;

struct MugChain {
  testing::TestSystem system;
  std::optional<ids::SimGroundTruth> truth;
  std::map<std::string, ids::ExplorationResult> results;
  Subscription truth_sub, result_sub;
  Publisher<ids::ExplorationGoal> goals;

  MugChain(const std::string& name, uint32_t seed) : system(name) {
    system.start_service("robot_sim", "robot_sim", "robot_sim.textproto",
                         "camera_enabled: false\nseed: " + std::to_string(seed) + "\nscene: \"" +
                             testing::source_dir() + "/deploy/scenes/mug.textproto\"\n");
    system.start_service("finger_sensing", "finger_sensing", "finger_sensing.textproto");
    system.start_service("exploration", "exploration", "exploration.textproto");
    auto& node = system.node();
    truth_sub = node.subscribe<ids::SimGroundTruth>("rt/sim/ground_truth", qos::kLatched,
                                                    [this](const ids::SimGroundTruth& t) { truth = t; });
    result_sub = node.subscribe<ids::ExplorationResult>(
        "rt/exploration/result", qos::kCommand, [this](const ids::ExplorationResult& r) { results[r.goal_id()] = r; });
    goals = node.advertise<ids::ExplorationGoal>("rt/exploration/goal", qos::kCommand);
  }

  bool ready() {
    return system.wait_for(
        [&] { return truth && goals.matched_subscribers() > 0 && result_sub.matched_publishers() > 0; }, 30s);
  }

  const ids::ExplorationResult* run(const std::string& id, const std::string& behaviour, const Vector3& estimate,
                                    const std::map<std::string, double>& parameters = {}) {
    ids::ExplorationGoal goal;
    goal.goal_id(id);
    goal.behavior(behaviour);
    goal.estimate(msgs::to_point(estimate));
    for (const auto& [name, v] : parameters) {
      ids::NamedValue named;
      named.name(name);
      named.value(v);
      goal.parameters().push_back(named);
    }
    goals.publish(goal);
    if (!system.wait_for([&] { return results.count(id) > 0; }, 180s)) return nullptr;
    return &results[id];
  }
};

double value(const ids::ExplorationResult& r, const std::string& name) {
  for (const auto& v : r.values()) {
    if (v.name() == name) return v.value();
  }
  return std::nan("");
}

TEST(HandleSearchIntegration, FindsTheMugsHandleAndScansAroundItWithoutMovingIt) {
  MugChain chain("handle_search", 2);
  ASSERT_TRUE(chain.ready()) << chain.system.logs();
  const auto& mug = chain.truth->objects()[0];
  const Isometry3 X_BaseMug = msgs::to_eigen(mug.pose());
  const double true_bearing = std::atan2(X_BaseMug.linear()(1, 0), X_BaseMug.linear()(0, 0));
  // A vision centroid: a few millimetres off, at mid-height.
  const Vector3 estimate = X_BaseMug.translation() + Vector3(0.004, -0.003, 0.04);

  const auto* found = chain.run("handle-1", "find_handle", estimate);
  ASSERT_TRUE(found) << chain.system.logs();
  ASSERT_EQ(found->status(), ids::GoalStatus_Constants::SUCCEEDED) << found->message() << "\n" << chain.system.logs();
  const double bearing = value(*found, "bearing");
  const double error = std::abs(std::remainder(bearing - true_bearing, 2 * M_PI));
  std::cout << "handle bearing " << bearing * 180 / M_PI << " deg, truth " << true_bearing * 180 / M_PI
            << " deg, error " << error * 180 / M_PI << " deg, found after turning "
            << value(*found, "found_at") * 180 / M_PI << " deg, " << found->scan().size() << " scan points, "
            << found->duration() << " s of robot time\n";
  EXPECT_LT(error, 20.0 * M_PI / 180);
  EXPECT_EQ(value(*found, "contacts"), 0.0);

  const auto* scan = chain.run("scan-1", "scan_object", estimate);
  ASSERT_TRUE(scan) << chain.system.logs();
  ASSERT_EQ(scan->status(), ids::GoalStatus_Constants::SUCCEEDED) << scan->message();
  size_t left = 0;
  for (const auto& p : scan->scan()) left += p.finger() == ids::ScanPoint_Constants::LEFT_FINGER ? 1 : 0;
  std::cout << "scan: " << scan->scan().size() << " points (" << left << " left finger), " << scan->duration()
            << " s of robot time\n";
  EXPECT_GT(scan->scan().size(), 200u);
  EXPECT_GT(left, 50u);
  EXPECT_GT(scan->scan().size() - left, 50u);

  // The ground truth of after both: the mug where it was.
  const auto before = msgs::to_stamp(chain.truth->header().stamp());
  ASSERT_TRUE(chain.system.wait_for([&] { return msgs::to_stamp(chain.truth->header().stamp()) > before; }, 10s));
  EXPECT_FALSE(chain.truth->objects()[0].disturbed()) << "moved " << chain.truth->objects()[0].displacement();
  EXPECT_EQ(chain.truth->collisions(), 0u);
}

std::optional<Vector3> point(const ids::ExplorationResult& r, const std::string& name) {
  for (const auto& p : r.points()) {
    if (p.name() == name) return msgs::to_eigen(p.point());
  }
  return std::nullopt;
}

double yaw_of_truth(const ids::ObjectTruth& o) {
  const Isometry3 X = msgs::to_eigen(o.pose());
  return std::atan2(X.linear()(1, 0), X.linear()(0, 0));
}

// One trial's end of Table II: find the handle, then grasp it and turn the mug by a random angle
// (here -100 degrees) about its axis; the truth's yaw changes by the turn, the mug is set down
// (not held) and was not pushed.
TEST(HandleSearchIntegration, FindsTheHandleThenGraspsItAndTurnsTheMug) {
  MugChain chain("grasp_and_turn", 3);
  ASSERT_TRUE(chain.ready()) << chain.system.logs();
  const ids::ObjectTruth before = chain.truth->objects()[0];
  ASSERT_TRUE(before.has_handle());
  const Vector3 estimate = msgs::to_eigen(before.pose().position()) + Vector3(0.004, -0.003, 0.04);
  const auto* found = chain.run("handle-g", "find_handle", estimate);
  ASSERT_TRUE(found) << chain.system.logs();
  ASSERT_EQ(found->status(), ids::GoalStatus_Constants::SUCCEEDED) << found->message();
  const auto handle = point(*found, "handle"), axis = point(*found, "axis");
  ASSERT_TRUE(handle && axis);

  const double turn = -100.0 * M_PI / 180;
  const auto* grasp = chain.run("grasp-g", "grasp_and_turn", *handle,
                                {{"axis_x", axis->x()}, {"axis_y", axis->y()}, {"turn", turn}, {"lift", 0.02}});
  ASSERT_TRUE(grasp) << chain.system.logs();
  std::cout << "grasp_and_turn: " << grasp->message() << " (" << grasp->duration() << " s of robot time)\n";
  ASSERT_EQ(grasp->status(), ids::GoalStatus_Constants::SUCCEEDED) << grasp->message() << "\n" << chain.system.logs();
  EXPECT_EQ(value(*grasp, "grasped"), 1.0);
  EXPECT_NEAR(value(*grasp, "turned"), turn, 1e-9);
  EXPECT_GT(value(*grasp, "grasp_width"), 0.008);

  // A truth published after the result (so after the release).
  const auto seen = msgs::to_stamp(chain.truth->header().stamp());
  ASSERT_TRUE(chain.system.wait_for([&] { return msgs::to_stamp(chain.truth->header().stamp()) > seen; }, 10s));
  const ids::ObjectTruth after = chain.truth->objects()[0];
  const double turned = std::remainder(yaw_of_truth(after) - yaw_of_truth(before), 2 * M_PI);
  std::cout << "mug yaw changed by " << turned * 180 / M_PI << " deg (asked " << turn * 180 / M_PI
            << "), handle pixels visible " << before.handle_pixels_visible() << " -> " << after.handle_pixels_visible()
            << "\n";
  EXPECT_LT(std::abs(std::remainder(turned - turn, 2 * M_PI)), 5.0 * M_PI / 180);
  EXPECT_FALSE(after.grasped());
  EXPECT_FALSE(after.disturbed()) << "moved " << after.displacement();
  EXPECT_NEAR(after.pose().position().z(), 0.0, 1e-9) << "on the table";
  EXPECT_EQ(chain.truth->collisions(), 0u);
}

}  // namespace
}  // namespace proxfusion
