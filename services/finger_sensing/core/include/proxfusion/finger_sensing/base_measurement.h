#pragma once
// The MEASURE_BASE command: the base value c of each selected sensor is the mean of the next N
// raw readings, taken with nothing in front of the sensor (paper, Fig. 4: "the average of ten
// sensor readings when no object was present"). The caller is responsible for the "nothing in
// front"; a measurement with a saturated reading is refused.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "proxfusion/finger_sensing/calibration.h"

namespace proxfusion::finger_sensing {

struct BaseResult {
  bool ok = false;
  std::string message;
  std::array<bool, kSensors> measured{};
  std::array<double, kSensors> mean{};    ///< counts
  std::array<double, kSensors> spread{};  ///< sample standard deviation, counts
  uint32_t samples = 0;
};

class BaseMeasurement {
 public:
  /// Starts collecting `samples` readings of the sensors marked in `sensors`.
  void start(uint32_t samples, const std::array<bool, kSensors>& sensors);
  bool active() const { return active_; }
  /// Feeds one raw frame; returns the result when the last reading arrived.
  std::optional<BaseResult> add(const Counts& counts);
  void cancel() { active_ = false; }

 private:
  bool active_ = false;
  uint32_t wanted_ = 0;
  std::array<bool, kSensors> sensors_{};
  std::vector<Counts> readings_;
};

/// The calibration with the measured sensors' c (and noise floor = max(min_floor, sigmas *
/// spread)) replaced by the measurement's.
FingerCalibration apply_base(const FingerCalibration& calibration, const BaseResult& result, double noise_floor_sigmas,
                             double min_noise_floor);

}  // namespace proxfusion::finger_sensing
