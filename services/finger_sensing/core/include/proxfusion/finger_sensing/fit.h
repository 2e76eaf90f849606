#pragma once
// Fitting Equation 1's constants of a sensor from readings at known distances, and the samples
// file `proxfusion finger-calibrate` reads.
//
// The fit minimises the count residuals of y = c + exp(alpha + beta x) (alpha = ln a,
// beta = ln b, x in cm), each weighted by the sensor's noise at that count
// (sigma = noise_sigma + noise_relative * (y - c)), with Levenberg-Marquardt started from a
// weighted log-linear fit. c is the mean of the base readings (nothing in range) when there are
// any, as in the paper (Fig. 4); otherwise, or with fit_base, c is fitted too.
#include <optional>
#include <string>
#include <vector>

#include "proxfusion/finger_sensing/calibration.h"

namespace proxfusion::finger_sensing {

/// One reading of the samples file.
struct CalibrationSample {
  int sensor = 0;
  std::optional<double> distance_m;  ///< empty: a base reading, nothing in front of the sensor
  double count = 0.0;
};

/// Reads a samples file (CSV, see services/finger_sensing/README.md):
///   # comment
///   sensor,distance_m,count
///   3,0.0125,6021
///   3,base,2210
/// Throws std::runtime_error("file:line: reason") on the first bad line.
std::vector<CalibrationSample> read_samples_file(const std::string& path);

struct FitOptions {
  bool fit_base = false;     ///< fit c even when base readings exist
  double noise_sigma = 8.0;  ///< counts, for the weights
  double noise_relative = 0.005;
  int max_iterations = 200;
  /// Noise floor: max(min_noise_floor, noise_floor_sigmas * spread of the base readings), or
  /// default_noise_floor without base readings.
  double noise_floor_sigmas = 6.0;
  double min_noise_floor = 50.0;
  double default_noise_floor = 50.0;
};

struct SensorFit {
  bool ok = false;
  std::string message;            ///< why not, when !ok
  SensorCalibration calibration;  ///< a, b, c, noise floor and the fit figures
  bool c_fitted = false;
  size_t samples = 0;   ///< distance samples used
  size_t excluded = 0;  ///< saturated, or at/below c + noise floor for the distance figures
  size_t base_samples = 0;
  double base_spread = 0.0;  ///< counts (sample standard deviation)
  double rms_counts = 0.0;   ///< RMS of y - model(x)
  double rms_cm = 0.0;       ///< RMS of Equation 1(y) - x over samples in range
  double max_cm = 0.0;
  int iterations = 0;
};

/// Fits one sensor. `distance_cm_count`: (x cm >= 0, y counts); `base_counts`: readings with
/// nothing in range.
SensorFit fit_sensor(const std::vector<std::pair<double, double>>& distance_cm_count,
                     const std::vector<double>& base_counts, const FitOptions& options = {});

}  // namespace proxfusion::finger_sensing
