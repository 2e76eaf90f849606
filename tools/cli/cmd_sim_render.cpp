// proxfusion sim-render SCENE --out DIR [--seed N] [--tool X,Y,Z,YAW] [--width M] [--no-noise]
// Renders one frame of a simulated scene into DIR: color.png, depth.png (16-bit mm),
// camera_info.json and ground_truth.json. SCENE is a scene file or the name of one in
// deploy/scenes. The arm is where the scene puts it, or at --tool (metres, radians).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <sstream>

#include "cli.h"
#include "proxfusion/robot_sim/render_files.h"

namespace proxfusion::cli {

namespace {

constexpr const char* kUsage =
    "usage: proxfusion sim-render SCENE --out DIR [--seed N] [--tool X,Y,Z,YAW] [--width M] [--no-noise]\n"
    "  one simulated RGB-D frame of SCENE (a scene file or a name in deploy/scenes) into DIR: color.png,\n"
    "  depth.png (16-bit mm), camera_info.json, ground_truth.json; --tool in m and rad, --width in m\n";

int run_sim_render(Args args) {
  const std::string out = take_option(args, "--out", "");
  const std::string seed_text = take_option(args, "--seed", "");
  const std::string tool = take_option(args, "--tool", "");
  const std::string width_text = take_option(args, "--width", "");
  const bool no_noise = take_flag(args, "--no-noise");
  expect_positional(args, 1, "SCENE");
  if (out.empty()) throw UsageError("--out DIR is required");
  const int64_t seed_option = seed_text.empty() ? -1 : to_integer("--seed", seed_text, 0, UINT32_MAX);
  const double width = width_text.empty() ? 0.0 : to_number("--width", width_text, 0.0, 1.0);
  const std::vector<double> v = tool.empty() ? std::vector<double>{} : to_numbers("--tool", tool, 4);
  for (size_t i = 0; i < std::min<size_t>(v.size(), 3); ++i) {
    if (std::abs(v[i]) > 10.0) throw UsageError("--tool X,Y,Z are metres in the base frame (got '" + tool + "')");
  }
  const std::string scene = resolve_scene(args[0]);
  {
    const sim::SceneFile file = sim::load_scene_file(scene);
    const uint32_t seed = seed_option < 0 ? file.scene->seed() : static_cast<uint32_t>(seed_option);
    sim::MeshCache meshes;
    sim::Simulation simulation(sim::build_world(file, seed, meshes), 0);
    if (!width_text.empty()) {
      sim::GripperCommandInput g;
      g.id = 1;
      g.width = width;
      simulation.command_gripper(g);
    }
    if (!v.empty()) {
      sim::ArmCommandInput a;
      a.id = 1;
      a.X_BaseTool_target = robot::tool_pose_pointing_down(Vector3(v[0], v[1], v[2]), v[3]);
      a.linear_speed = 10.0;
      simulation.command_arm(a);
    }
    for (int k = 0; k < 100000 && simulation.in_motion(); ++k) simulation.step(0.002);
    if (simulation.arm_state().last_result == sim::ArmResult::kRejected ||
        simulation.arm_state().last_result == sim::ArmResult::kCollision) {
      std::cerr << "proxfusion sim-render: the arm cannot go there: " << simulation.arm_state().fault_message << "\n";
      return 1;
    }
    sim::RenderFilesOptions options;
    options.noise = !no_noise;
    options.frame_seed = seed;
    sim::write_render_files(simulation, out, options);
    std::cout << "wrote " << out << "/{color.png,depth.png,camera_info.json,ground_truth.json} (scene "
              << simulation.world().scene_name << ", seed " << seed << ")\n";
  }
  return 0;
}

}  // namespace

const Command kSimRenderCommand = {"sim-render", "render one simulated RGB-D frame of a scene to files", kUsage,
                                   run_sim_render};

}  // namespace proxfusion::cli
