// The simulator's handle contact and grasping: the mug's handle resists the fingers as a box of
// its own (but not a finger turning round the mug at 16 cm), both pads on it carry the mug,
// one pad or air carry nothing, a carried mug set into the table faults, and ground truth's
// handle pixels follow where the handle faces.
#include <gtest/gtest.h>

#include <cmath>

#include "proxfusion/robot_sim/simulation.h"
#include "sim_test_helpers.h"

namespace proxfusion::sim {
namespace {

using testing::load_world;
using testing::move_tool;
using testing::set_width;

double angle_between(double a, double b) { return std::abs(std::remainder(a - b, 2 * M_PI)); }

// The mug standing at `axis` turned `yaw`, and the poses of a grasp of its handle: closing axis
// along the mug's y (tangent to the circle about its axis), the fingers' centre 6.2 cm out
// along the handle (the fingers, 2 cm across, clear of the body's 5 cm outline), on the middle
// of the handle's box in y (shifted by `offset`), the tips `tip_z` above the table.
struct MugScene {
  Simulation sim;
  Vector3 axis;
  double yaw;
  double finger_length;

  explicit MugScene(double yaw_, const Vector3& axis_ = Vector3(0.58, 0.0, 0.0))
      : sim(load_world("mug"), 0), axis(axis_), yaw(yaw_) {
    SimObject& mug = sim.mutable_world().objects[0];
    mug.X_BaseObject = Isometry3::Identity();
    mug.X_BaseObject.linear() = rotation_z(yaw);
    mug.X_BaseObject.translation() = axis;
    mug.X_BaseObject_initial = mug.X_BaseObject;
    finger_length = sim.world().robot.gripper.finger_length;
  }
  const SimObject& mug() const { return sim.world().objects[0]; }
  // Tool position and yaw of the grasp turned `turned` about the mug's axis.
  Vector3 tool_position(double turned, double tip_z, double offset = 0.0) const {
    const double b = yaw + turned;
    const Vector3 in_mug(0.062, mug_handle_y() + offset, 0.0);
    Vector3 p = axis + rotation_z(b) * in_mug;
    p.z() = tip_z + finger_length;
    return p;
  }
  double tool_yaw(double turned) const { return yaw + turned + 0.5 * M_PI; }
  double mug_handle_y() const { return handle_y_; }
  void set_handle_y(double y) { handle_y_ = y; }

  // Over the handle, open to 6 cm, down to the grasp height.
  void approach(double offset = 0.0) {
    set_handle_y(mug().handle.center().y());
    move_tool(sim, tool_position(0, 0.13, offset), tool_yaw(0));
    set_width(sim, 0.06, false);
    move_tool(sim, tool_position(0, 0.015, offset), tool_yaw(0), 0.02);
  }
  // Lift, then turn about the mug's axis in 10 degree chords.
  void lift_and_turn(double turn, double lift) {
    move_tool(sim, tool_position(0, 0.015 + lift), tool_yaw(0), 0.02);
    const int steps = static_cast<int>(std::ceil(std::abs(turn) / (10 * M_PI / 180)));
    for (int k = 1; k <= steps; ++k)
      move_tool(sim, tool_position(turn * k / steps, 0.015 + lift), tool_yaw(turn * k / steps), 0.02);
  }

 private:
  double handle_y_ = 0.0;
};

TEST(MeshHandle, TheMugsHandleIsTheBoxOfTheVerticesOutsideItsBodyAndPlainShapesHaveNone) {
  const World world = load_world("mug");
  const SimObject& mug = world.objects[0];
  ASSERT_TRUE(mug.handle.found);
  // The body's outline includes the rim's lip (4.4-5.0 cm round the rim); the handle is on +x.
  EXPECT_NEAR(mug.handle.body_radius, 0.049, 0.001);
  EXPECT_NEAR(mug.handle.min.x(), 0.050, 0.001);
  EXPECT_NEAR(mug.handle.max.x(), 0.0674, 0.0005);
  EXPECT_NEAR(mug.handle.min.y(), -0.0100, 0.0005);
  EXPECT_NEAR(mug.handle.max.y(), 0.0046, 0.0005);
  EXPECT_NEAR(mug.handle.min.z(), 0.0154, 0.001);
  EXPECT_NEAR(mug.handle.max.z(), 0.0679, 0.001);
  ASSERT_EQ(mug.contact.size(), 2u) << "the body's cylinder and the handle's box";
  EXPECT_EQ(mug.contact[0].kind, ContactVolume::Kind::kCylinder);
  EXPECT_DOUBLE_EQ(mug.contact[0].radius, 0.047) << "the scene's contact_radius";
  EXPECT_EQ(mug.contact[1].kind, ContactVolume::Kind::kBox);
  EXPECT_TRUE(mug.contact[1].center.isApprox(mug.handle.center()));

  EXPECT_FALSE(measure_handle(mesh::make_cylinder(0.04, 0.1, 48)).found);
  EXPECT_FALSE(measure_handle(mesh::make_box(Vector3(0.1, 0.05, 0.05))).found);
  const World cubes = load_world("cubes");
  for (const auto& o : cubes.objects) {
    if (o.type != "box") continue;
    ASSERT_EQ(o.contact.size(), 1u);
    EXPECT_FALSE(o.handle.found);
    EXPECT_NEAR(o.contact[0].center.z(), o.contact[0].half_extents.z(), 1e-12) << "bottom on the object's origin";
  }
}

TEST(Grasp, BothPadsOnTheHandleCarryTheMugThroughALiftAndATurnAndItSettlesUprightWhereSetDown) {
  MugScene scene(0.3);
  Simulation& sim = scene.sim;
  scene.approach();
  ASSERT_EQ(sim.arm_state().last_result, ArmResult::kSucceeded) << sim.arm_state().fault_message;
  EXPECT_FALSE(sim.grasped(0)) << "open round the handle, nothing held";
  set_width(sim, 0.0, false);
  ASSERT_TRUE(sim.grasped(0));
  const double handle_width = scene.mug().handle.max.y() - scene.mug().handle.min.y();
  // Squeezed until both pads press grasp_squeeze_compression into the handle's box.
  EXPECT_NEAR(sim.gripper_state().width, handle_width - 2 * sim.world().robot.grasp_squeeze_compression, 0.0005);
  EXPECT_FALSE(sim.disturbed(0)) << "centred on the handle: closing pushed nothing";

  const double turn = 100.0 * M_PI / 180;
  scene.lift_and_turn(turn, 0.02);
  ASSERT_EQ(sim.arm_state().last_result, ArmResult::kSucceeded) << sim.arm_state().fault_message;
  const SimObject& mug = scene.mug();
  EXPECT_NEAR(mug.X_BaseObject.translation().z(), 0.02, 1e-6) << "lifted with the tool";
  EXPECT_LT((mug.X_BaseObject.translation() - scene.axis).head<2>().norm(), 0.0005) << "turned about its own axis";
  EXPECT_LT(angle_between(yaw_of(mug.X_BaseObject.linear()), scene.yaw + turn), 1e-6);

  // Set down 1 mm above the table and open: released, upright on the table.
  move_tool(sim, scene.tool_position(turn, 0.016), scene.tool_yaw(turn), 0.02);
  ASSERT_TRUE(sim.grasped(0));
  set_width(sim, 0.06, false);
  EXPECT_FALSE(sim.grasped(0));
  EXPECT_NEAR(mug.X_BaseObject.translation().z(), sim.world().table.top_z, 1e-12);
  EXPECT_NEAR(mug.X_BaseObject.linear()(2, 2), 1.0, 1e-12) << "upright";
  EXPECT_LT(angle_between(yaw_of(mug.X_BaseObject.linear()), scene.yaw + turn), 1e-6);
  EXPECT_LT((mug.X_BaseObject.translation() - scene.axis).head<2>().norm(), 0.0005);
  EXPECT_FALSE(sim.disturbed(0)) << "the turn is not a push";
  EXPECT_LT(mug.displacement(), 1e-9) << "its reference is where it was set down";
  // Lifting clear leaves it there.
  move_tool(sim, scene.tool_position(turn, 0.13), scene.tool_yaw(turn), 0.05);
  EXPECT_NEAR(mug.X_BaseObject.translation().z(), 0.0, 1e-12);
  EXPECT_EQ(sim.collisions(), 0u);
}

TEST(Grasp, OnePadOnlyOrClosingOnAirCarriesNothing) {
  {
    // Air: over the empty table.
    MugScene scene(0.0);
    Simulation& sim = scene.sim;
    move_tool(sim, Vector3(0.4, -0.3, 0.05 + scene.finger_length), 0.0);
    set_width(sim, 0.06, false);
    set_width(sim, 0.0, false);
    EXPECT_EQ(sim.gripper_state().last_result, GripperResult::kReached);
    EXPECT_FALSE(sim.grasped(0));
  }
  {
    // One pad: the grasp 2 cm off along the closing axis, closed to 4 cm: the left pad presses
    // (and pushes) the handle, the right one never reaches it.
    MugScene scene(0.0);
    Simulation& sim = scene.sim;
    scene.approach(0.02);
    ASSERT_EQ(sim.arm_state().last_result, ArmResult::kSucceeded) << sim.arm_state().fault_message;
    set_width(sim, 0.04, false);
    EXPECT_FALSE(sim.grasped(0));
    EXPECT_TRUE(sim.disturbed(0)) << "the one pad pushed the mug";
    const Vector3 before = scene.mug().X_BaseObject.translation();
    move_tool(sim, sim.arm_state().X_BaseTool.translation() + Vector3(0, 0, 0.02), scene.tool_yaw(0), 0.02);
    EXPECT_FALSE(sim.grasped(0));
    EXPECT_NEAR(scene.mug().X_BaseObject.translation().z(), 0.0, 1e-12) << "left on the table";
    EXPECT_LT((scene.mug().X_BaseObject.translation() - before).norm(), 1e-9);
  }
}

TEST(Grasp, LoweringACarriedMugIntoTheTableIsACollisionFault) {
  MugScene scene(-1.0);
  Simulation& sim = scene.sim;
  scene.approach();
  set_width(sim, 0.0, false);
  ASSERT_TRUE(sim.grasped(0));
  move_tool(sim, scene.tool_position(0, 0.035), scene.tool_yaw(0), 0.02);
  // Back down 5 mm lower than it was picked up: its bottom would go into the table.
  move_tool(sim, scene.tool_position(0, 0.010), scene.tool_yaw(0), 0.02);
  const auto arm = sim.arm_state();
  EXPECT_EQ(arm.last_result, ArmResult::kCollision);
  EXPECT_EQ(arm.status, ArmStatus::kFault);
  EXPECT_NE(arm.fault_message.find("carried mug hit the table"), std::string::npos) << arm.fault_message;
  EXPECT_EQ(sim.collisions(), 1u);
  EXPECT_TRUE(sim.grasped(0)) << "still held";
  EXPECT_GE(scene.mug().X_BaseObject.translation().z(), -0.0005);
  EXPECT_LT(scene.mug().X_BaseObject.translation().z(), 0.002) << "stopped at the table";
}

TEST(Grasp, AFingerTurningRoundTheMugAt16CmStillMissesTheHandle) {
  // find_handle's motion: the gripper open to 16 cm over the axis (here 6 mm off it), the tips
  // 6 mm above the table, a whole turn in 9 degree steps: no contact, the mug not moved.
  MugScene scene(0.4);
  Simulation& sim = scene.sim;
  const Vector3 centre = scene.axis + Vector3(0.004, -0.0045, 0.0);
  move_tool(sim, centre + Vector3(0, 0, 0.15 + scene.finger_length), 0.0);
  set_width(sim, 0.16, false);
  move_tool(sim, centre + Vector3(0, 0, 0.006 + scene.finger_length), 0.0, 0.02);
  for (int k = 1; k <= 40; ++k) {
    move_tool(sim, centre + Vector3(0, 0, 0.006 + scene.finger_length), k * 9.0 * M_PI / 180, 0.02);
    ASSERT_EQ(sim.arm_state().last_result, ArmResult::kSucceeded) << k << ": " << sim.arm_state().fault_message;
    ASSERT_FALSE(sim.gripper_state().in_contact) << "touched at " << k * 9 << " deg";
  }
  EXPECT_LT(scene.mug().displacement(), 1e-12);
}

TEST(Grasp, APadPressedOnTheHandlesBoxReadsAsPressed) {
  // The box encloses the handle's mesh: at the grasp the sensors facing the handle see the pad
  // pressed (a negative distance), which is what contact detection needs.
  MugScene scene(0.0);
  Simulation& sim = scene.sim;
  scene.approach();
  set_width(sim, 0.0, false);
  ASSERT_TRUE(sim.grasped(0));
  for (int sensor : {4, 5, 12, 13}) {
    bool pressed = false;
    for (const auto& ray : sim.cast_sensor(sensor)) pressed = pressed || (ray && ray->distance < 0.0);
    EXPECT_TRUE(pressed) << "sensor " << sensor;
  }
}

TEST(HandlePixels, TheHandleTowardsTheCameraIsSeenAndTurnedAwayItIsHidden) {
  // The camera is at x = 1.25 looking towards -x: the handle (mug +x) at yaw 0 faces it.
  MugScene facing(0.0);
  const auto seen = facing.sim.handle_pixels_visible();
  ASSERT_EQ(seen.size(), 1u);
  MugScene away(M_PI);
  const auto hidden = away.sim.handle_pixels_visible();
  MugScene side(0.5 * M_PI);
  const auto sideways = side.sim.handle_pixels_visible();
  EXPECT_GT(seen[0], 150u);
  EXPECT_LT(hidden[0], 5u);
  EXPECT_GT(sideways[0], 50u) << "side on, part of it shows";
  // The robot does not count: the gripper hanging in front of the handle changes nothing.
  move_tool(facing.sim, Vector3(0.75, 0.0, 0.06 + facing.finger_length), 0.5 * M_PI);
  EXPECT_EQ(facing.sim.handle_pixels_visible()[0], seen[0]);
  // Objects without a handle have none.
  Simulation cubes(load_world("cubes"), 0);
  for (uint32_t n : cubes.handle_pixels_visible()) EXPECT_EQ(n, 0u);
}

}  // namespace
}  // namespace proxfusion::sim
