// proxfusion sim-render SCENE --out DIR [--seed N] [--tool X,Y,Z,YAW] [--width M] [--no-noise]
// Renders one frame of a simulated scene into DIR: color.png, depth.png (16-bit mm),
// camera_info.json and ground_truth.json. SCENE is a scene file or the name of one in
// deploy/scenes. The arm is where the scene puts it, or at --tool (metres, radians).
#include <iostream>
#include <sstream>

#include "cli.h"
#include "proxfusion/robot_sim/render_files.h"

namespace proxfusion::cli {

int run_sim_render(Args args) {
  const std::string out = take_option(args, "--out", "");
  const std::string seed_text = take_option(args, "--seed", "");
  const std::string tool = take_option(args, "--tool", "");
  const std::string width = take_option(args, "--width", "");
  const bool no_noise = take_flag(args, "--no-noise");
  if (args.size() != 1 || out.empty()) {
    std::cerr
        << "usage: proxfusion sim-render SCENE --out DIR [--seed N] [--tool X,Y,Z,YAW] [--width M] [--no-noise]\n";
    return 2;
  }
  std::string scene = args[0];
  if (scene.find('/') == std::string::npos && scene.find(".textproto") == std::string::npos) {
    scene = std::string(PROXFUSION_SOURCE_DIR) + "/deploy/scenes/" + scene + ".textproto";
  }
  try {
    const sim::SceneFile file = sim::load_scene_file(scene);
    const uint32_t seed = seed_text.empty() ? file.scene->seed() : static_cast<uint32_t>(std::stoul(seed_text));
    sim::MeshCache meshes;
    sim::Simulation simulation(sim::build_world(file, seed, meshes), 0);
    if (!width.empty()) {
      sim::GripperCommandInput g;
      g.id = 1;
      g.width = std::stod(width);
      simulation.command_gripper(g);
    }
    if (!tool.empty()) {
      std::stringstream in(tool);
      std::string part;
      std::vector<double> v;
      while (std::getline(in, part, ',')) v.push_back(std::stod(part));
      if (v.size() != 4) throw std::invalid_argument("--tool takes X,Y,Z,YAW");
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
  } catch (const std::exception& error) {
    std::cerr << "proxfusion sim-render: " << error.what() << "\n";
    return 2;
  }
  return 0;
}

}  // namespace proxfusion::cli
