#pragma once
// Shared helpers of the simulator's tests.
#include <string>

#include "proxfusion/robot_sim/simulation.h"

namespace proxfusion::sim::testing {

inline std::string scene_path(const std::string& name) {
  return std::string(PROXFUSION_SOURCE_DIR) + "/deploy/scenes/" + name + ".textproto";
}

inline World load_world(const std::string& name, uint32_t seed = 1) {
  MeshCache meshes;
  return build_world(load_scene_file(scene_path(name)), seed, meshes);
}

/// Runs the physics until the arm and the gripper are still (or `max_time` s of simulated time).
inline void settle(Simulation& sim, double max_time = 20.0, double dt = 0.002) {
  for (double t = 0; t < max_time && sim.in_motion(); t += dt) sim.step(dt);
}

inline void move_tool(Simulation& sim, const Vector3& position, double yaw, double speed = 0.0) {
  static uint64_t id = 1000;
  ArmCommandInput command;
  command.id = ++id;
  command.X_BaseTool_target = robot::tool_pose_pointing_down(position, yaw);
  command.linear_speed = speed;
  sim.command_arm(command);
  settle(sim);
}

inline void set_width(Simulation& sim, double width, bool stop_on_contact = true) {
  static uint64_t id = 5000;
  GripperCommandInput command;
  command.id = ++id;
  command.width = width;
  command.stop_on_contact = stop_on_contact;
  sim.command_gripper(command);
  settle(sim);
}

}  // namespace proxfusion::sim::testing
