#include "proxfusion/finger_sensing/sensor_model.h"

#include <algorithm>
#include <cmath>

namespace proxfusion::finger_sensing {

double expected_count(const SensorModel& model, const std::optional<SurfaceView>& view) {
  if (!view) return model.c;
  const double scale = std::clamp(view->reflectivity, 0.0, 1.0) * std::clamp(view->cos_incidence, 0.0, 1.0);
  const double x = view->distance_cm;
  // Compressed pad: the same law on a slower slope (b^(-0.25 delta) with delta = -x).
  const double exponent = x >= 0.0 ? x : model.contact_exponent * x;
  return scale * model.a * std::pow(model.b, exponent) + model.c;
}

double noise_sigma(const SensorModel& model, double expected) {
  return model.noise_sigma + model.noise_relative * std::max(0.0, expected - model.c);
}

uint32_t draw_count(const SensorModel& model, const std::optional<SurfaceView>& view, std::mt19937_64& rng) {
  const double mean = expected_count(model, view);
  std::normal_distribution<double> noise(0.0, noise_sigma(model, mean));
  const double y = std::round(mean + noise(rng));
  return static_cast<uint32_t>(std::clamp(y, 0.0, static_cast<double>(model.saturation)));
}

std::array<SensorModel, kSensors> draw_sensor_models(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> base(1800.0, 2600.0);
  std::array<SensorModel, kSensors> models;
  for (SensorModel& m : models) {
    m.a = 18000.0 * (1.0 + 0.04 * unit(rng));
    m.b = 0.35 + 0.01 * unit(rng);
    m.c = base(rng);
  }
  return models;
}

SensorCalibration calibration_of(const SensorModel& model, double noise_floor) {
  SensorCalibration cal;
  cal.a = model.a;
  cal.b = model.b;
  cal.c = model.c;
  cal.noise_floor = noise_floor;
  return cal;
}

SensorModel model_of(const SensorCalibration& calibration) {
  SensorModel model;
  model.a = calibration.a;
  model.b = calibration.b;
  model.c = calibration.c;
  return model;
}

}  // namespace proxfusion::finger_sensing
