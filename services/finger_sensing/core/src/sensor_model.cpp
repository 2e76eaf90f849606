#include "proxfusion/finger_sensing/sensor_model.h"

namespace proxfusion::finger_sensing {

double expected_count(const SensorModel& model, const std::optional<SurfaceView>& view) {
  return robot::expected_count(model, model.law, view);
}

double noise_sigma(const SensorModel& model, double expected) { return robot::noise_sigma(model, model.law, expected); }

uint32_t draw_count(const SensorModel& model, const std::optional<SurfaceView>& view, std::mt19937_64& rng) {
  return robot::draw_count(model, model.law, expected_count(model, view), rng);
}

std::array<SensorModel, kSensors> draw_sensor_models(uint64_t seed) {
  static_assert(kSensors == robot::kSensorCount, "one board, sixteen sensors");
  const auto board = robot::draw_board(robot::processor_default(), seed);
  std::array<SensorModel, kSensors> models;
  for (int i = 0; i < kSensors; ++i) static_cast<robot::ProximityConstants&>(models[i]) = board[i];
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
