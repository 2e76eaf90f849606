#pragma once
// The forward model of the finger proximity/contact sensors (Patel & Correll 2016, as the paper
// uses them): an IR emitter/receiver under a transparent elastomer pad. One implementation for
// the simulator (its truth) and finger_sensing (its synthetic data and default model):
//
//   y = r * g(theta) * a * b^x + c + noise            x >= 0: distance from the pad surface, cm
//   y = r * g(theta) * a * b^(-k * d) + c + noise      in contact, the pad compressed by d cm
//   noise ~ N(0, sigma),  sigma = noise_base + noise_relative * (y - c),  y in [0, saturation]
//
// with r the surface's IR reflectivity (1: the reference surface the sensors are calibrated on;
// brighter surfaces exceed 1), g(theta) = cos(theta) for the incidence angle, k the contact slope.
// Under contact the count keeps rising, on a slower slope: the rate of change peaks at contact
// whatever the reflectivity, which contact detection uses. a, b, c differ per sensor; a board's
// sensors are drawn around a model's nominal a and b, with c uniform in [c_min, c_max].
//
// Equation 1 of the paper inverts the noiseless part (finger_sensing/calibration.h).
#include <array>
#include <cstdint>
#include <optional>
#include <random>

#include "proxfusion/robot/gripper_model.h"

namespace proxfusion::pb {
class FingerSensorModel;
}

namespace proxfusion::robot {

/// One sensor's constants of y = a b^x + c (x in cm).
struct ProximityConstants {
  double a = 0.0;  ///< counts above c at x = 0, reference surface, normal incidence
  double b = 0.0;  ///< signal decay per cm, 0 < b < 1
  double c = 0.0;  ///< base value: the count with nothing in range
};

/// The law every sensor of a board shares, and how the board's per-sensor constants spread.
struct ProximityModel {
  double a = 0.0;         ///< nominal a, counts
  double a_spread = 0.0;  ///< per-sensor a within a (1 +- a_spread)
  double b = 0.0;         ///< nominal b, per cm
  double b_spread = 0.0;  ///< per-sensor b within b +- b_spread
  double c_min = 0.0;     ///< per-sensor c uniform in [c_min, c_max], counts
  double c_max = 0.0;
  double noise_base = 0.0;      ///< sigma with nothing in range, counts
  double noise_relative = 0.0;  ///< extra sigma per count of signal above c
  double saturation = 65535.0;  ///< the largest count
  double contact_slope = 0.0;   ///< k: slope of the compressed pad relative to free space
};

/// The simulator's truth: the defaults of proxfusion.pb.FingerSensorModel (idl/proto/scene.proto),
/// which a scene file may override (b = 0.30 per cm, c in [1800, 2600]).
ProximityModel simulator_truth();
/// finger_sensing's default model, for synthetic data when nothing was measured: a = 18000 within
/// +-4 %, b = 0.35 within +-0.01, c in [1800, 2600], noise 8 + 0.005 (y - c), k = 0.25.
ProximityModel processor_default();
/// The model in a scene file's FingerSensorModel (the cone and board seed stay with the simulator).
ProximityModel from_proto(const pb::FingerSensorModel& config);

/// A sensor with the model's nominal constants (c in the middle of its range).
ProximityConstants nominal_constants(const ProximityModel& model);
/// The 16 sensors of a board drawn from `seed` (for each sensor in turn: a, b, then c); a given
/// seed always gives the same board.
std::array<ProximityConstants, kSensorCount> draw_board(const ProximityModel& model, uint64_t seed);

/// What a sensor sees along one ray (or its axis).
struct SurfaceView {
  double distance_cm = 0.0;    ///< from the pad surface; negative: the pad is compressed by -distance_cm
  double reflectivity = 1.0;   ///< r (negative values count as 0)
  double cos_incidence = 1.0;  ///< g(theta) (negative values count as 0)
};

/// The noiseless signal above c of one view: r g(theta) a b^x (x, or k x when compressed).
double proximity_signal(const ProximityConstants& sensor, double contact_slope, const SurfaceView& view);
/// Noiseless count, neither saturated nor rounded: c + the signal, or c when nothing is in view.
double expected_count(const ProximityConstants& sensor, const ProximityModel& model,
                      const std::optional<SurfaceView>& view);
/// Noise sigma at a noiseless count.
double noise_sigma(const ProximityConstants& sensor, const ProximityModel& model, double expected);
/// One reading at a noiseless count: plus noise, clamped to [0, saturation], rounded.
uint32_t draw_count(const ProximityConstants& sensor, const ProximityModel& model, double expected,
                    std::mt19937_64& rng);

}  // namespace proxfusion::robot
