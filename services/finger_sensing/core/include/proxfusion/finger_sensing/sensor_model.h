#pragma once
// The forward model of one proximity/contact sensor, as the simulator implements it (issue 6):
//
//   y = r * g(theta) * a * b^x + c + noise          x >= 0: distance from the pad surface, cm
//   y = r * g(theta) * a * b^(-0.25 * delta) + c    in contact, the pad compressed by delta cm
//   noise ~ N(0, sigma),  sigma = 8 + 0.005 * (y - c) counts,  y saturates at 65535
//
// with r the surface's IR reflectivity in [0.1, 1] (1: the reference surface) and g(theta) ~
// cos(theta) for the incidence angle. Under contact the count keeps rising, on a slower slope:
// the rate of change peaks at contact whatever the reflectivity, which contact detection uses.
//
// This is used for synthetic data (tests, benchmarks, the shipped calibration file); the service
// itself only inverts the noiseless part (calibration.h, Equation 1).
#include <array>
#include <cstdint>
#include <optional>
#include <random>

#include "proxfusion/finger_sensing/calibration.h"

namespace proxfusion::finger_sensing {

struct SensorModel {
  double a = 18000.0;              ///< counts at x = 0 above c, reference surface, normal incidence
  double b = 0.35;                 ///< per cm
  double c = 2200.0;               ///< base value, counts
  double noise_sigma = 8.0;        ///< counts
  double noise_relative = 0.005;   ///< extra sigma per count of signal above c
  double contact_exponent = 0.25;  ///< slope of the compressed pad relative to free space
  uint32_t saturation = kMaxCount;
};

/// What a surface looks like to one sensor: nothing, or a surface at `distance_cm` along the axis
/// (negative: the pad is compressed by -distance_cm), with its reflectivity and incidence.
struct SurfaceView {
  double distance_cm = 0.0;
  double reflectivity = 1.0;   ///< r in [0.1, 1]
  double cos_incidence = 1.0;  ///< g(theta)
};

/// Noiseless count (not saturated, not rounded); `view` empty means nothing in range.
double expected_count(const SensorModel& model, const std::optional<SurfaceView>& view);
/// Noise sigma at a noiseless count.
double noise_sigma(const SensorModel& model, double expected);
/// A noisy, rounded, saturated reading.
uint32_t draw_count(const SensorModel& model, const std::optional<SurfaceView>& view, std::mt19937_64& rng);

/// Sixteen sensors as the simulator draws them from a seed: a = 18000 within +-4 %, b = 0.35
/// within +-0.01, c uniform in [1800, 2600].
std::array<SensorModel, kSensors> draw_sensor_models(uint64_t seed);

/// The model's noiseless constants as a calibration (what a perfect fit on the reference surface
/// would give), with the given noise floor.
SensorCalibration calibration_of(const SensorModel& model, double noise_floor = 50.0);
/// The inverse: a model whose noiseless response is the calibration's (noise from the defaults).
SensorModel model_of(const SensorCalibration& calibration);

}  // namespace proxfusion::finger_sensing
