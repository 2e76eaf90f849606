#pragma once
// A Hand on the simulator itself, for unit tests of the behaviours without DDS. Readings invert
// Equation 1 with each sensor's true a, b, c (as if calibrated on the reference surface, so darker
// surfaces read long, as real ones do) from noisy counts; contact comes from the geometry (the
// pad is pressed), standing in for finger_sensing's detector.
#include <cmath>

#include "proxfusion/exploration/hand.h"
#include "proxfusion/robot_sim/simulation.h"

namespace proxfusion::exploration::testing {

class SimHand : public Hand {
 public:
  explicit SimHand(sim::Simulation& sim) : sim_(sim) {}

  MotionOutcome move_to(const Isometry3& X_BaseTool, double speed) override { return move(X_BaseTool, speed, false); }
  MotionOutcome guarded_move_to(const Isometry3& X_BaseTool, double speed) override {
    return move(X_BaseTool, speed, true);
  }
  MotionOutcome move(const Isometry3& X_BaseTool, double speed, bool guarded) {
    sim::ArmCommandInput command;
    command.id = ++id_;
    command.X_BaseTool_target = X_BaseTool;
    command.linear_speed = speed;
    command.stop_on_contact = guarded;
    sim_.command_arm(command);
    run();
    ++moves;
    switch (sim_.arm_state().last_result) {
      case sim::ArmResult::kSucceeded:
        return MotionOutcome::kReached;
      case sim::ArmResult::kContact:
        return MotionOutcome::kContact;
      case sim::ArmResult::kCollision:
        ++collisions;
        return MotionOutcome::kCollision;
      case sim::ArmResult::kRejected:
        return MotionOutcome::kRejected;
      default:
        return MotionOutcome::kPreempted;
    }
  }
  MotionOutcome set_gripper(double width, bool stop_on_contact, double speed) override {
    sim::GripperCommandInput command;
    command.id = ++id_;
    command.width = width;
    command.stop_on_contact = stop_on_contact;
    command.speed = speed;
    sim_.command_gripper(command);
    run();
    const auto r = sim_.gripper_state().last_result;
    return r == sim::GripperResult::kContact
               ? MotionOutcome::kContact
               : (r == sim::GripperResult::kRejected ? MotionOutcome::kRejected : MotionOutcome::kReached);
  }
  FingerReading fingers() override {
    FingerReading r;
    const auto counts = sim_.sample_fingers();
    const auto poses =
        robot::sensor_poses(sim_.world().robot.gripper, sim_.arm_state().X_BaseTool, sim_.gripper_state().width);
    for (int i = 0; i < robot::kSensorCount; ++i) {
      const auto& p = sim_.sensors().parameters(i);
      const double signal = static_cast<double>(counts[i]) - p.c;
      r.valid[i] = signal > 40.0;  // 5 sigma of the base noise
      r.x[i] = r.valid[i] ? 0.01 * (std::log(signal) - std::log(p.a)) / std::log(p.b) : 0.0;
      r.S[i] = poses[i];
      bool pressed = false;
      for (const auto& ray : sim_.cast_sensor(i)) pressed = pressed || (ray && ray->distance < 0.0);
      r.contact[i] = pressed;
    }
    r.gripper_width = sim_.gripper_state().width;
    return r;
  }
  std::vector<FingerReading> finger_samples(int count) override {
    std::vector<FingerReading> out;
    for (int k = 0; k < count; ++k) {
      out.push_back(fingers());
      sim_.advance_idle(10'000'000);  // the board's next 10 ms sample
    }
    return out;
  }
  Isometry3 tool_pose() override { return sim_.arm_state().X_BaseTool; }
  void report(const std::string& phase, int attempt) override { phases.push_back(phase); }

  int moves = 0;
  int collisions = 0;
  std::vector<std::string> phases;

 private:
  void run() {
    for (int k = 0; k < 200000 && sim_.in_motion(); ++k) sim_.step(0.002);
  }
  sim::Simulation& sim_;
  uint64_t id_ = 0;
};

}  // namespace proxfusion::exploration::testing
