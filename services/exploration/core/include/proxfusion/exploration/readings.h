#pragma once
// The fingers at one hand position, from a few consecutive samples: per sensor the mean of its
// valid readings (valid when most samples are), contact when any sample saw one. Shared by the
// behaviours that stop and read between motions.
#include <array>
#include <limits>
#include <vector>

#include "proxfusion/exploration/hand.h"

namespace proxfusion::exploration {

struct AveragedReading {
  std::array<double, robot::kSensorCount> x{};      ///< m along each sensor's axis; inf when not valid
  std::array<bool, robot::kSensorCount> valid{};    ///< most samples valid
  std::array<bool, robot::kSensorCount> contact{};  ///< any sample saw contact
  bool any_contact = false;
  std::array<Isometry3, robot::kSensorCount> S;  ///< X_BaseSensor at the last sample
  double gripper_width = 0.0;
  StampNs stamp = 0;

  Vector3 point(int sensor) const { return robot::measured_point(S[sensor], x[sensor]); }
};

/// Throws std::invalid_argument on no samples.
AveragedReading average_readings(const std::vector<FingerReading>& samples);

}  // namespace proxfusion::exploration
