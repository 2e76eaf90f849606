#pragma once
// One paired sample in, the finger state out: Equation 1 distances, contact flags (SAI), the 16
// sensor poses S0-S15 in the base frame at the sample's time, and the proximity points.
#include <array>
#include <limits>
#include <vector>

#include "proxfusion/finger_sensing/calibration.h"
#include "proxfusion/finger_sensing/contact_detector.h"
#include "proxfusion/finger_sensing/pairing.h"
#include "proxfusion/robot/gripper_model.h"

namespace proxfusion::finger_sensing {

struct ProcessorSettings {
  robot::GripperGeometry geometry;
  ContactSettings contact;
  bool contact_enabled = true;
};

/// Distance reported for a sensor with nothing in range: "farther than anything it can see",
/// so comparisons like "x > epsilon" (Algorithms 1 and 2) keep moving; `valid` says so too.
inline constexpr double kNotInRange = std::numeric_limits<double>::infinity();

struct FingerReading {
  StampNs stamp = 0;
  uint32_t sequence = 0;
  StampNs arm_stamp = 0;
  double gripper_width = 0.0;                 ///< m
  std::array<double, kSensors> distance_m{};  ///< along each sensor's +z; kNotInRange when !valid; 0 in contact
  std::array<bool, kSensors> valid{};
  std::array<bool, kSensors> contact{};  ///< SAI
  std::array<ContactChange, kSensors> change{};
  std::array<Isometry3, kSensors> X_BaseSensor;
  Counts raw{};
};

struct ProximityPoint {
  Vector3 p_Base;  ///< m, base frame
  int sensor = 0;
};

class FingerProcessor {
 public:
  FingerProcessor(const ProcessorSettings& settings, const FingerCalibration& calibration);

  /// Processes one sample; samples must come in stamp order (StatePairer guarantees it).
  void process(const PairedSample& sample, FingerReading* reading);

  /// New constants (e.g. a measured base value): the contact detectors start over.
  void set_calibration(const FingerCalibration& calibration);
  const FingerCalibration& calibration() const { return calibration_; }
  const ContactDetector& detector(int sensor) const { return detectors_[sensor]; }

 private:
  ProcessorSettings settings_;
  FingerCalibration calibration_;
  std::vector<ContactDetector> detectors_;
  std::array<Vector3, kSensors> previous_position_;
  std::array<double, kSensors> axial_position_{};  // each sensor's travel along its own axis, m
  bool have_previous_ = false;
};

/// Appends the point of every valid sensor: distance_m along its +z from X_BaseSensor.
void append_proximity_points(const FingerReading& reading, std::vector<ProximityPoint>* points);

}  // namespace proxfusion::finger_sensing
