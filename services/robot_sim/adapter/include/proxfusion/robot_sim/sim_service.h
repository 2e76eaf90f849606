#pragma once
// The DDS face of the simulator: a robot driver's interface (arm and gripper commands in, their
// state out), the device streams a real robot's camera and finger board would give (RGB-D frames,
// raw finger counts), ground truth for evaluation, and scene resets for trials.
//
// Time: every sample is stamped with simulated time. In FAST mode a motion runs as fast as the
// CPU allows (sensor samples and states are published for every 10 ms of simulated time, as the
// board would, only sooner); when nothing moves, simulated time follows the wall clock, so idle
// streams keep their nominal rates. Camera frames follow simulated time, at most
// max_camera_fps_wall a wall second.
#include <memory>

#include "proxfusion/robot_sim/simulation.h"
#include "proxfusion/transport/service_main.h"
#include "robot_sim.pb.h"

namespace proxfusion::sim {

class SimService {
 public:
  SimService(ServiceContext& context, const pb::RobotSimConfig& config);
  ~SimService();

  /// For tests: the simulation this service drives.
  Simulation& simulation() { return *sim_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Simulation* sim_;
};

}  // namespace proxfusion::sim
