// proxfusion sim-finger-samples --out FILE [--scene NAME] [--reflectivity R] [--repeats N]
//                               [--max-distance M] [--step M] [--base N]
// Readings of the simulated finger sensors at known distances from a flat plate of the given IR
// reflectivity (1 = the reference surface), as `proxfusion finger-calibrate` reads them
// (sensor,distance_m,count), plus readings with nothing in front (sensor,base,count): the
// simulator's counterpart of moving a calibration surface to known distances from each sensor.
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iostream>

#include "cli.h"
#include "proxfusion/robot_sim/simulation.h"

namespace proxfusion::cli {

namespace {

constexpr const char* kUsage =
    "usage: proxfusion sim-finger-samples --out FILE [--scene NAME] [--reflectivity R] [--repeats N]\n"
    "                                     [--max-distance M] [--step M] [--base N]\n"
    "  simulated finger readings in front of a plate at known distances (m), for finger-calibrate\n";

int run_sim_finger_samples(Args args) {
  const std::string out_path = take_option(args, "--out", "");
  std::string scene = take_option(args, "--scene", "cubes");
  const double reflectivity = to_number("--reflectivity", take_option(args, "--reflectivity", "1.0"), 0.0, 10.0);
  const int repeats = static_cast<int>(to_integer("--repeats", take_option(args, "--repeats", "5"), 1, 1000));
  const double max_distance = to_number("--max-distance", take_option(args, "--max-distance", "0.06"), 0.0025, 1.0);
  // The plate steps from 2.5 mm to --max-distance: at most 10000 distances per sensor.
  const double step = to_number("--step", take_option(args, "--step", "0.0025"), 1e-4, 1.0);
  const int base_readings = static_cast<int>(to_integer("--base", take_option(args, "--base", "10"), 0, 100000));
  expect_positional(args, 0, "");
  if (out_path.empty()) throw UsageError("--out FILE is required");
  scene = resolve_scene(scene);
  sim::MeshCache meshes;
  sim::World world = sim::build_world(sim::load_scene_file(scene), 1, meshes);
  world.objects.clear();  // an empty table: nothing but the plate in front of the sensors
  sim::Simulation simulation(world, 0);
  // Hand high above the table, wide open: no other surface within range of any sensor.
  sim::GripperCommandInput open;
  open.id = 1;
  open.width = world.robot.gripper.max_width;
  simulation.command_gripper(open);
  sim::ArmCommandInput up;
  up.id = 2;
  up.X_BaseTool_target = robot::tool_pose_pointing_down(Vector3(0.6, 0.0, 0.45), 0.0);
  up.linear_speed = 10.0;
  simulation.command_arm(up);
  for (int k = 0; k < 100000 && simulation.in_motion(); ++k) simulation.step(0.002);

  std::ofstream out(out_path);
  if (!out) throw std::runtime_error(out_path + ": cannot write (" + std::strerror(errno) + ")");
  out << "# Simulated finger sensor readings (robot_sim, scene " << world.scene_name << ", board seed "
      << world.finger_sensors.board_seed() << ") in front of a flat plate of reflectivity " << reflectivity << ",\n"
      << "# written by proxfusion sim-finger-samples.\n"
      << "sensor,distance_m,count\n";
  for (int k = 0; k < base_readings; ++k) {
    const auto counts = simulation.sample_fingers();
    for (int i = 0; i < robot::kSensorCount; ++i) out << i << ",base," << counts[i] << "\n";
  }
  // A 4 cm square plate, 2 mm thick, facing each sensor in turn at each distance.
  auto plate_mesh =
      std::make_shared<sim::TriangleMesh>(mesh::make_box_at(Vector3(0.04, 0.04, 0.002), Vector3(0, 0, -0.001)));
  sim::SimObject plate;
  plate.id = "calibration_plate";
  plate.type = "box";
  plate.mesh = plate_mesh;
  plate.bvh = std::make_shared<sim::MeshBvh>(plate_mesh);
  plate.reflectivity = reflectivity;
  plate.fixed = true;
  plate.contact = {sim::ContactVolume::box(Vector3(0, 0, 0.001), Vector3(0.02, 0.02, 0.001))};
  const auto poses =
      robot::sensor_poses(world.robot.gripper, simulation.arm_state().X_BaseTool, simulation.gripper_state().width);
  for (int i = 0; i < robot::kSensorCount; ++i) {
    for (double d = 0.0025; d <= max_distance + 1e-9; d += step) {
      // The plate's front face (its +z side) at distance d along the sensor's axis, facing it.
      Isometry3 X_BasePlate = poses[i] * make_pose_rpy(Vector3(0, 0, d), M_PI, 0, 0);
      plate.X_BaseObject = X_BasePlate;
      simulation.mutable_world().objects = {plate};
      for (int r = 0; r < repeats; ++r) out << i << "," << d << "," << simulation.sample_fingers()[i] << "\n";
    }
  }
  out.flush();
  if (!out) throw std::runtime_error(out_path + ": write failed");
  std::cout << "wrote " << out_path << "\n";
  return 0;
}

}  // namespace

const Command kSimFingerSamplesCommand = {"sim-finger-samples",
                                          "simulated finger readings at known distances, for finger-calibrate", kUsage,
                                          run_sim_finger_samples};

}  // namespace proxfusion::cli
