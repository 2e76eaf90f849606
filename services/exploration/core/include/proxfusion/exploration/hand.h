#pragma once
// What a behaviour needs of the robot: move the tool and wait for the arm to say the motion
// ended, set the gripper, and read the fingers as they were at (or after) the end of the last
// motion. The exploration service implements it over DDS; tests implement it over the simulator.
// Blocking calls return when the robot reports, or throw BehaviourStopped (cancelled, or the
// robot stopped answering).
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "proxfusion/common/geometry.h"
#include "proxfusion/common/time.h"
#include "proxfusion/robot/gripper_model.h"

namespace proxfusion::exploration {

class BehaviourStopped : public std::runtime_error {
 public:
  enum class Why { kCancelled, kTimedOut, kShutdown };
  BehaviourStopped(Why why, const std::string& what) : std::runtime_error(what), why_(why) {}
  Why why() const { return why_; }

 private:
  Why why_;
};

/// The fingers at one sample, as finger_sensing reports them.
struct FingerReading {
  std::array<double, robot::kSensorCount> x{};      ///< m along each sensor's axis (Equation 1)
  std::array<bool, robot::kSensorCount> valid{};    ///< x is in range
  std::array<bool, robot::kSensorCount> contact{};  ///< SAI: contact detected
  std::array<Isometry3, robot::kSensorCount> S;     ///< X_BaseSensor
  double gripper_width = 0.0;
  StampNs stamp = 0;  ///< of the sample (robot time)

  /// The surface point sensor i measures (S_i + x_i along its axis); only when valid.
  Vector3 point(int sensor) const { return robot::measured_point(S[sensor], x[sensor]); }
};

enum class MotionOutcome { kReached, kCollision, kRejected, kPreempted, kContact };

class Hand {
 public:
  virtual ~Hand() = default;
  /// Moves the tool to X_BaseTool at `speed` m/s and waits until the arm reports the end.
  virtual MotionOutcome move_to(const Isometry3& X_BaseTool, double speed) = 0;
  /// The same as a guarded move: it stops where a fingertip or a pad first touches anything
  /// (kContact, short of the target) and otherwise returns what move_to does.
  virtual MotionOutcome guarded_move_to(const Isometry3& X_BaseTool, double speed) = 0;
  /// Sets the gripper opening (m) and waits until it stops (kReached or kContact).
  virtual MotionOutcome set_gripper(double width, bool stop_on_contact, double speed) = 0;
  /// A finger sample taken after the last completed motion.
  virtual FingerReading fingers() = 0;
  /// `count` consecutive finger samples taken after the last completed motion (the hand still).
  virtual std::vector<FingerReading> finger_samples(int count) = 0;
  virtual Isometry3 tool_pose() = 0;
  /// Progress for the caller (goal feedback); may be ignored.
  virtual void report(const std::string& phase, int attempt) = 0;
};

}  // namespace proxfusion::exploration
