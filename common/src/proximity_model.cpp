#include "proxfusion/robot/proximity_model.h"

#include <algorithm>
#include <cmath>

#include "scene.pb.h"

namespace proxfusion::robot {

ProximityModel from_proto(const pb::FingerSensorModel& config) {
  // In ProximityModel's order (the getters name the fields).
  return {config.a(),          config.a_spread(),     config.b(),          config.b_spread(),
          config.c_min(),      config.c_max(),        config.noise_base(), config.noise_relative(),
          config.saturation(), config.contact_slope()};
}

ProximityModel simulator_truth() { return from_proto(pb::FingerSensorModel()); }

ProximityModel processor_default() {
  ProximityModel m;
  m.a = 18000.0;
  m.a_spread = 0.04;
  m.b = 0.35;
  m.b_spread = 0.01;
  m.c_min = 1800.0;
  m.c_max = 2600.0;
  m.noise_base = 8.0;
  m.noise_relative = 0.005;
  m.saturation = 65535.0;
  m.contact_slope = 0.25;
  return m;
}

ProximityConstants nominal_constants(const ProximityModel& model) {
  return {model.a, model.b, 0.5 * (model.c_min + model.c_max)};
}

std::array<ProximityConstants, kSensorCount> draw_board(const ProximityModel& model, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> base(model.c_min, model.c_max);
  std::array<ProximityConstants, kSensorCount> board;
  for (ProximityConstants& sensor : board) {
    sensor.a = model.a * (1.0 + model.a_spread * unit(rng));
    sensor.b = model.b + model.b_spread * unit(rng);
    sensor.c = base(rng);
  }
  return board;
}

double proximity_signal(const ProximityConstants& sensor, double contact_slope, const SurfaceView& view) {
  const double x = view.distance_cm;
  // Pressed into the pad: the surface still nears the emitter, but the elastomer yields little,
  // so the effective optical distance changes more slowly.
  const double x_eff = x >= 0.0 ? x : contact_slope * x;
  return std::max(0.0, view.reflectivity) * std::max(0.0, view.cos_incidence) * sensor.a * std::pow(sensor.b, x_eff);
}

double expected_count(const ProximityConstants& sensor, const ProximityModel& model,
                      const std::optional<SurfaceView>& view) {
  if (!view) return sensor.c;
  return sensor.c + proximity_signal(sensor, model.contact_slope, *view);
}

double noise_sigma(const ProximityConstants& sensor, const ProximityModel& model, double expected) {
  return std::max(0.0, model.noise_base + model.noise_relative * std::max(0.0, expected - sensor.c));
}

uint32_t draw_count(const ProximityConstants& sensor, const ProximityModel& model, double expected,
                    std::mt19937_64& rng) {
  std::normal_distribution<double> noise(0.0, noise_sigma(sensor, model, expected));
  const double y = std::clamp(expected + noise(rng), 0.0, model.saturation);
  return static_cast<uint32_t>(std::lround(y));
}

}  // namespace proxfusion::robot
