#pragma once
// The simulated proximity/contact sensors (Patel & Correll 2016, as the paper uses them): an IR
// emitter/receiver under a transparent elastomer pad. Count y = r cos(theta) a b^x + c + noise,
// x = distance from the pad surface in cm, r = the surface's IR reflectivity (1 = the reference
// surface the sensors were calibrated on), theta = incidence angle; averaged over a narrow cone.
// Pressed into a surface by d cm the count keeps rising on a slower slope, y = r a b^(-k d) + c,
// which makes the rate of change peak at contact whatever the reflectivity. Saturates at 65535.
#include <array>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "proxfusion/robot/gripper_model.h"
#include "scene.pb.h"

namespace proxfusion::sim {

struct SensorParameters {
  double a = 18000;  ///< counts
  double b = 0.30;   ///< per cm
  double c = 2000;   ///< base value, counts
};

/// What one ray of a sensor's cone finds.
struct RayReturn {
  double distance = 0.0;  ///< m from the pad surface along the ray; negative: pressed in
  double reflectivity = 1.0;
  double cos_incidence = 1.0;
};

class FingerSensorModel {
 public:
  explicit FingerSensorModel(const pb::FingerSensorModel& config);

  /// Noise-free count from the returns of a sensor's rays (no return: that ray sees nothing).
  double expected_count(int sensor, const std::vector<std::optional<RayReturn>>& rays) const;
  /// One reading: expected count plus noise, saturated and rounded.
  uint32_t sample(int sensor, const std::vector<std::optional<RayReturn>>& rays, std::mt19937_64& rng) const;
  /// Ray directions in the sensor frame (+z first, then the cone ring).
  const std::vector<Eigen::Vector3d>& ray_directions() const { return directions_; }
  const SensorParameters& parameters(int sensor) const { return parameters_[sensor]; }
  /// Distance (m) beyond which a return is lost in the noise (signal below one noise sigma).
  double max_range() const { return max_range_; }
  const pb::FingerSensorModel& config() const { return config_; }

 private:
  pb::FingerSensorModel config_;
  std::array<SensorParameters, robot::kSensorCount> parameters_;
  std::vector<Eigen::Vector3d> directions_;
  double max_range_ = 0.06;
};

}  // namespace proxfusion::sim
