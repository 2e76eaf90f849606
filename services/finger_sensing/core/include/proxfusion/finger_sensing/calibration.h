#pragma once
// Per-sensor calibration and Equation 1 of the paper:
//
//   y = a * b^x + c          (the sensor's response; x in cm from the pad surface, y in counts)
//   x = (log(y - c) - log a) / log b                                              (Equation 1)
//
// a, b, c differ per sensor; c (the base value) is the count with nothing in range. Equation 1 is
// evaluated in centimetres, as in the paper; distance_m() is the one place where the result
// becomes metres, the unit of everything else in the system.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "proxfusion/finger_sensing/types.h"

namespace proxfusion::finger_sensing {

/// Centimetres <-> metres: the only conversion of the service (Equation 1's constants are per cm).
constexpr double kMetresPerCentimetre = 0.01;
inline double to_metres(double cm) { return cm * kMetresPerCentimetre; }
inline double to_centimetres(double m) { return m / kMetresPerCentimetre; }

struct SensorCalibration {
  double a = 18000.0;         ///< counts above c with the reference surface on the pad (x = 0)
  double b = 0.35;            ///< signal decay per cm, 0 < b < 1
  double c = 2000.0;          ///< base value, counts
  double noise_floor = 50.0;  ///< counts above c at or below which nothing is in range

  /// Informational: how the constants were obtained (kept in the file, not used to compute).
  uint32_t fit_samples = 0;
  double fit_rms_counts = 0.0;
  double fit_rms_cm = 0.0;
  uint32_t base_samples = 0;
  double base_spread = 0.0;
};

/// Equation 1, x in cm. Only defined for y > c: callers check in_range() first.
double equation1_cm(const SensorCalibration& calibration, double count);
/// The response y = a b^x + c at x cm (the inverse of Equation 1, without noise).
double count_at_cm(const SensorCalibration& calibration, double x_cm);
/// True when the count says something is in range: y > c + noise floor.
inline bool in_range(const SensorCalibration& calibration, double count) {
  return count > calibration.c + calibration.noise_floor;
}
/// Distance in metres along the sensor's axis, or nothing when the count is at or below
/// c + noise floor (never the log of a non-positive number). Counts above the reference surface's
/// response at x = 0 (a compressed pad, a brighter surface) give 0: the surface cannot be closer
/// than the pad.
std::optional<double> distance_m(const SensorCalibration& calibration, double count);

struct FingerCalibration {
  std::array<SensorCalibration, kSensors> sensors;
  std::string surface = "reference";
  std::string source;
};

/// Loads a FingerCalibrationFile (Protobuf text). Throws ConfigError naming file, line and field
/// when it does not parse, breaks a schema rule, misses a sensor, repeats one, or has b >= 1.
FingerCalibration load_calibration_file(const std::string& path);
/// The calibration as a FingerCalibrationFile in text format, after `header` ('#' lines; the
/// first should be "# proto-message: proxfusion.pb.FingerCalibrationFile").
std::string calibration_to_text(const FingerCalibration& calibration, const std::vector<std::string>& header);
/// Writes calibration_to_text() to `path` atomically (a temporary file renamed over it).
/// Throws std::runtime_error when the file cannot be written.
void save_calibration_file(const FingerCalibration& calibration, const std::string& path,
                           const std::vector<std::string>& header);
/// The header line every calibration file starts with.
inline constexpr const char* kCalibrationFileHeader = "# proto-message: proxfusion.pb.FingerCalibrationFile";

}  // namespace proxfusion::finger_sensing
