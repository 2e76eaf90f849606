#include "proxfusion/finger_sensing/base_measurement.h"

#include <algorithm>
#include <cmath>

namespace proxfusion::finger_sensing {

void BaseMeasurement::start(uint32_t samples, const std::array<bool, kSensors>& sensors) {
  active_ = true;
  wanted_ = std::max<uint32_t>(1, samples);
  sensors_ = sensors;
  readings_.clear();
  readings_.reserve(wanted_);
}

std::optional<BaseResult> BaseMeasurement::add(const Counts& counts) {
  if (!active_) return std::nullopt;
  readings_.push_back(counts);
  if (readings_.size() < wanted_) return std::nullopt;
  active_ = false;
  BaseResult result;
  result.samples = wanted_;
  result.measured = sensors_;
  result.ok = true;
  for (int i = 0; i < kSensors; ++i) {
    if (!sensors_[i]) continue;
    double sum = 0.0;
    bool saturated = false;
    for (const Counts& r : readings_) {
      sum += r[i];
      saturated = saturated || r[i] >= kMaxCount;
    }
    const double mean = sum / readings_.size();
    double ss = 0.0;
    for (const Counts& r : readings_) ss += (r[i] - mean) * (r[i] - mean);
    result.mean[i] = mean;
    result.spread[i] = readings_.size() > 1 ? std::sqrt(ss / (readings_.size() - 1)) : 0.0;
    if (saturated) {
      result.ok = false;
      result.message += (result.message.empty() ? "" : "; ") + std::string("sensor ") + std::to_string(i) +
                        " saturated: something is on it";
    }
  }
  return result;
}

FingerCalibration apply_base(const FingerCalibration& calibration, const BaseResult& result, double noise_floor_sigmas,
                             double min_noise_floor) {
  FingerCalibration out = calibration;
  for (int i = 0; i < kSensors; ++i) {
    if (!result.measured[i]) continue;
    SensorCalibration& cal = out.sensors[i];
    cal.c = result.mean[i];
    cal.noise_floor = std::max(min_noise_floor, noise_floor_sigmas * result.spread[i]);
    cal.base_samples = result.samples;
    cal.base_spread = result.spread[i];
  }
  return out;
}

}  // namespace proxfusion::finger_sensing
