// grasp_and_turn on the simulator's YCB mug (its arm, fingers and handle contact, through the
// SimHand of sim_hand.h): after find_handle, the mug turned by the requested angle about its
// axis and set down where it stood; a grasp at a wrong handle point fails without carrying it.
#include "proxfusion/exploration/grasp_and_turn.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "exploration.pb.h"
#include "proxfusion/exploration/handle_search.h"
#include "sim_hand.h"

namespace proxfusion::exploration {
namespace {

double angle_between(double a, double b) { return std::abs(std::remainder(a - b, 2 * M_PI)); }
double deg(double rad) { return rad * 180.0 / M_PI; }

struct MugTrial {
  sim::MeshCache meshes;
  sim::Simulation sim;
  testing::SimHand hand{sim};
  HandleSearchParameters search = handle_search_parameters(pb::ExplorationConfig());
  GraspParameters grasp = grasp_parameters(pb::ExplorationConfig());

  explicit MugTrial(uint32_t seed)
      : sim(sim::build_world(sim::load_scene_file(std::string(PROXFUSION_SOURCE_DIR) + "/deploy/scenes/mug.textproto"),
                             seed, meshes),
            0) {
    search.gripper = grasp.gripper = sim.world().robot.gripper;
  }
  const sim::SimObject& mug() const { return sim.world().objects[0]; }
  double yaw() const { return yaw_of(mug().X_BaseObject.linear()); }
  Vector3 handle() const { return mug().X_BaseObject * mug().handle.center(); }
  Vector3 axis() const { return mug().X_BaseObject.translation(); }
  // A vision centroid a few millimetres off, at mid-height (as handle_search_test gives it).
  HandleSearchResult find() { return find_handle(hand, axis() + Vector3(0.004, -0.003, 0.04), search, true); }
};

// Where a turn of `turn` about the mug's axis puts a point that was at `p`.
Vector3 turned(const Vector3& axis, const Vector3& p, double turn) {
  Vector3 q = axis + rotation_z(turn) * (p - axis);
  q.z() = p.z();
  return q;
}

TEST(GraspAndTurn, TurnsTheSimulatedMugByTheRequestedAngleAfterFindHandle) {
  const std::vector<std::pair<uint32_t, double>> trials = {{1u, 90.0}, {2u, -120.0}, {3u, 90.0}};
  for (const auto& [seed, degrees] : trials) {
    MugTrial t(seed);
    const HandleSearchResult found = t.find();
    ASSERT_TRUE(found.found) << "seed " << seed << ": " << found.message;
    const double yaw0 = t.yaw();
    const Vector3 handle0 = t.handle(), axis0 = t.axis();
    const double turn = degrees * M_PI / 180;
    const auto r = grasp_and_turn(t.hand, found.handle_point, found.axis.head<2>(), turn, 0.02, t.grasp);
    ASSERT_TRUE(r.grasped) << "seed " << seed << ": " << r.message;
    EXPECT_TRUE(r.released) << r.message;
    EXPECT_DOUBLE_EQ(r.turned, turn);
    EXPECT_GT(r.grasp_width, 0.008) << "the handle is 1.5 cm across";
    EXPECT_FALSE(r.contact_points.empty());
    const double yaw_error = angle_between(t.yaw() - yaw0, turn);
    const double handle_error = (t.handle() - turned(axis0, handle0, turn)).norm();
    std::cout << "seed " << seed << ", turn " << degrees << " deg: yaw off by " << deg(yaw_error)
              << " deg, handle off by " << handle_error * 1000 << " mm, " << r.message << "\n";
    EXPECT_LT(yaw_error, 5.0 * M_PI / 180) << "seed " << seed;
    EXPECT_LT(handle_error, 0.01) << "seed " << seed;
    EXPECT_FALSE(t.sim.grasped(0));
    EXPECT_FALSE(t.sim.disturbed(0));
    EXPECT_NEAR(t.mug().X_BaseObject.translation().z(), 0.0, 1e-12) << "on the table";
    EXPECT_EQ(t.sim.collisions(), 0u);
    // It ends clear above the cup (the caller goes home).
    EXPECT_GT(t.hand.tool_pose().translation().z() - t.grasp.gripper.finger_length, 0.081);
  }
}

TEST(GraspAndTurn, AGraspAtAHandlePoint3CmWrongFailsAndCarriesNothing) {
  MugTrial t(4);
  const HandleSearchResult found = t.find();
  ASSERT_TRUE(found.found) << found.message;
  const Vector3 axis = found.axis;
  const Vector3 at = found.handle_point;
  const double r = (at - axis).head<2>().norm();
  // Along the circle about the axis (the bearing wrong by 3 cm of arc), and out along it.
  const std::vector<Vector3> wrong = {turned(axis, at, 0.03 / r), turned(axis, at, -0.03 / r),
                                      at + 0.03 * Vector3(at.x() - axis.x(), at.y() - axis.y(), 0).normalized()};
  for (const Vector3& estimate : wrong) {
    const Vector3 before = t.axis();
    const double yaw_before = t.yaw();
    const auto g = grasp_and_turn(t.hand, estimate, axis.head<2>(), 0.5 * M_PI, 0.02, t.grasp);
    std::cout << "3 cm off: " << g.message << "\n";
    EXPECT_FALSE(g.grasped) << g.message;
    EXPECT_FALSE(g.message.empty());
    EXPECT_EQ(g.turned, 0.0);
    EXPECT_FALSE(t.sim.grasped(0)) << "not carried";
    EXPECT_NEAR(t.mug().X_BaseObject.translation().z(), 0.0, 1e-12) << "still on the table";
    EXPECT_LT(angle_between(t.yaw(), yaw_before), 1e-9) << "not turned";
    EXPECT_LT((t.axis() - before).norm(), 0.01);
    EXPECT_GT(t.hand.tool_pose().translation().z() - t.grasp.gripper.finger_length, 0.081) << "lifted clear";
  }
}

TEST(GraspAndTurnBehaviour, BadRequestsAreRejectedWithAReason) {
  const GraspAndTurnBehaviour b(grasp_parameters(pb::ExplorationConfig()));
  BehaviourRequest ok;
  ok.behaviour = "grasp_and_turn";
  ok.estimate = Vector3(0.64, 0.01, 0.03);
  ok.parameters = {{"axis_x", 0.58}, {"axis_y", 0.0}, {"turn", 1.0}};
  EXPECT_EQ(b.check(ok), "");
  auto without = [&](const std::string& name) {
    BehaviourRequest r = ok;
    r.parameters.erase(name);
    return b.check(r);
  };
  EXPECT_EQ(without("axis_x"), "parameter 'axis_x' is missing");
  EXPECT_EQ(without("axis_y"), "parameter 'axis_y' is missing");
  EXPECT_EQ(without("turn"), "parameter 'turn' is missing");
  BehaviourRequest bad = ok;
  bad.parameters["turn"] = std::nan("");
  EXPECT_EQ(b.check(bad), "parameter 'turn' is not finite");
  bad = ok;
  bad.parameters["turn"] = 7.0;
  EXPECT_NE(b.check(bad).find("more than a whole turn"), std::string::npos);
  bad = ok;
  bad.estimate.x() = std::numeric_limits<double>::infinity();
  EXPECT_NE(b.check(bad).find("no handle point"), std::string::npos);
  bad = ok;
  bad.estimate = Vector3(0.9, 0.3, 0.03);
  EXPECT_NE(b.check(bad).find("from the cup's axis"), std::string::npos) << b.check(bad);
  bad = ok;
  bad.estimate = Vector3(0.59, 0.0, 0.03);
  EXPECT_NE(b.check(bad).find("from the cup's axis"), std::string::npos) << "inside the body";
  bad = ok;
  bad.parameters["lift"] = -0.01;
  EXPECT_EQ(b.check(bad), "lift must be in [0, 0.2] m");
}

TEST(GraspParameters, TheStructsDefaultsAreTheSchemas) {
  const GraspParameters schema = grasp_parameters(pb::ExplorationConfig());
  const GraspParameters code;
  EXPECT_EQ(schema.open_width, code.open_width);
  EXPECT_EQ(schema.min_grasp_width, code.min_grasp_width);
  EXPECT_EQ(schema.handle_depth, code.handle_depth);
  EXPECT_EQ(schema.body_radius, code.body_radius);
  EXPECT_EQ(schema.body_clearance, code.body_clearance);
  EXPECT_EQ(schema.tip_below_estimate, code.tip_below_estimate);
  EXPECT_EQ(schema.cup_height, code.cup_height);
  EXPECT_EQ(schema.approach_clearance, code.approach_clearance);
  EXPECT_EQ(schema.descend_step, code.descend_step);
  EXPECT_EQ(schema.obstacle_margin, code.obstacle_margin);
  EXPECT_EQ(schema.turn_step, code.turn_step);
  EXPECT_EQ(schema.fast_speed, code.fast_speed);
  EXPECT_EQ(schema.slow_speed, code.slow_speed);
  EXPECT_EQ(schema.gripper_speed, code.gripper_speed);
  EXPECT_EQ(schema.lift, code.lift);
  EXPECT_EQ(schema.set_down_clearance, code.set_down_clearance);
  EXPECT_EQ(schema.max_centring_shift, code.max_centring_shift);
  EXPECT_EQ(schema.min_axis_distance, code.min_axis_distance);
  EXPECT_EQ(schema.max_axis_distance, code.max_axis_distance);
  EXPECT_EQ(schema.left_sensors, code.left_sensors);
  EXPECT_EQ(schema.right_sensors, code.right_sensors);
  EXPECT_EQ(schema.samples_per_step, code.samples_per_step);
}

// The measurement of the README: 20 seeds of the mug scene (its yaw and position from the seed),
// find_handle from a vision-like centroid, then grasp_and_turn by a random turn in +-180 deg
// drawn from the seed. Success: grasped, turned, released, the mug not disturbed.
TEST(GraspAndTurn, TwentyMugSeeds) {
  int found = 0, succeeded = 0;
  std::vector<double> yaw_errors, handle_errors, axis_errors, moved;
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    MugTrial t(seed);
    const HandleSearchResult h = t.find();
    if (!h.found) continue;
    ++found;
    std::mt19937 rng(seed);
    const double turn = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
    const double yaw0 = t.yaw();
    const Vector3 handle0 = t.handle(), axis0 = t.axis();
    const auto r = grasp_and_turn(t.hand, h.handle_point, h.axis.head<2>(), turn, 0.02, t.grasp);
    const bool ok = r.grasped && r.released && r.turned == turn && !t.sim.disturbed(0) && !t.sim.grasped(0);
    succeeded += ok ? 1 : 0;
    axis_errors.push_back((h.axis - axis0).head<2>().norm());
    if (r.grasped) {
      yaw_errors.push_back(angle_between(t.yaw() - yaw0, turn));
      handle_errors.push_back((t.handle() - turned(axis0, handle0, turn)).norm());
      moved.push_back((t.axis() - axis0).norm());
    }
    std::cout << "seed " << seed << ": bearing error " << deg(angle_between(h.bearing, yaw0)) << " deg, axis error "
              << axis_errors.back() * 1000 << " mm, turn " << deg(turn) << " deg -> " << (ok ? "ok" : "FAILED")
              << ", yaw error " << (r.grasped ? deg(yaw_errors.back()) : std::nan("")) << " deg: " << r.message << "\n";
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? std::nan("") : v[v.size() / 2];
  };
  const auto max = [](const std::vector<double>& v) {
    return v.empty() ? std::nan("") : *std::max_element(v.begin(), v.end());
  };
  std::cout << "grasp_and_turn on 20 mug seeds: handle found " << found << "/20, grasped, turned and released "
            << succeeded << "/20; yaw error after the turn median " << deg(median(yaw_errors)) << " deg, max "
            << deg(max(yaw_errors)) << " deg; handle position error median " << median(handle_errors) * 1000
            << " mm, max " << max(handle_errors) * 1000 << " mm (find_handle's axis error median "
            << median(axis_errors) * 1000 << " mm, max " << max(axis_errors) * 1000
            << " mm; the mug's axis moved by the turn about it: median " << median(moved) * 1000 << " mm, max "
            << max(moved) * 1000 << " mm)\n";
  EXPECT_GE(succeeded, 19);
  EXPECT_LT(max(yaw_errors), 5.0 * M_PI / 180);
}

}  // namespace
}  // namespace proxfusion::exploration
