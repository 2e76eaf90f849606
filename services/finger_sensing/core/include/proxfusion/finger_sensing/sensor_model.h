#pragma once
// Simulated sensors for synthetic data (tests, benchmarks, the shipped calibration file): the
// shared forward model of the finger sensors (proxfusion/robot/proximity_model.h, the same the
// simulator runs) with finger_sensing's default parameters (robot::processor_default()):
//
//   y = r * g(theta) * a * b^x + c + noise          x >= 0: distance from the pad surface, cm
//   y = r * g(theta) * a * b^(-0.25 * delta) + c    in contact, the pad compressed by delta cm
//   noise ~ N(0, sigma),  sigma = 8 + 0.005 * (y - c) counts,  y saturates at 65535
//
// The service itself only inverts the noiseless part (calibration.h, Equation 1).
#include <array>
#include <cstdint>
#include <optional>
#include <random>

#include "proxfusion/finger_sensing/calibration.h"
#include "proxfusion/robot/proximity_model.h"

namespace proxfusion::finger_sensing {

/// What a surface looks like to one sensor: a surface at `distance_cm` along the axis (negative:
/// the pad is compressed by -distance_cm), with its reflectivity r (1: the reference surface) and
/// incidence g(theta) ~ cos(theta).
using SurfaceView = robot::SurfaceView;

/// One sensor: its constants a, b, c (the default model's nominal ones unless set) and the law.
struct SensorModel : robot::ProximityConstants {
  SensorModel() : robot::ProximityConstants(robot::nominal_constants(robot::processor_default())) {}
  robot::ProximityModel law = robot::processor_default();
};

/// Noiseless count (not saturated, not rounded); `view` empty means nothing in range.
double expected_count(const SensorModel& model, const std::optional<SurfaceView>& view);
/// Noise sigma at a noiseless count.
double noise_sigma(const SensorModel& model, double expected);
/// A noisy, rounded, saturated reading.
uint32_t draw_count(const SensorModel& model, const std::optional<SurfaceView>& view, std::mt19937_64& rng);

/// Sixteen sensors of the default model drawn from a seed (robot::draw_board): a = 18000 within
/// +-4 %, b = 0.35 within +-0.01, c uniform in [1800, 2600].
std::array<SensorModel, kSensors> draw_sensor_models(uint64_t seed);

/// The model's noiseless constants as a calibration (what a perfect fit on the reference surface
/// would give), with the given noise floor.
SensorCalibration calibration_of(const SensorModel& model, double noise_floor = 50.0);
/// The inverse: a model whose noiseless response is the calibration's (the default law).
SensorModel model_of(const SensorCalibration& calibration);

}  // namespace proxfusion::finger_sensing
