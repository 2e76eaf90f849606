// proxfusion finger-calibrate SAMPLES --out FILE [--fit-base] [--surface NAME] [--note TEXT]...
//                            [--noise-floor-sigmas K] [--min-noise-floor N] [--default-noise-floor N]
// Fits Equation 1's a, b (and c, from the base readings or by the fit) of each of the 16 finger
// sensors from a samples file of readings at known distances, writes the calibration file
// (FingerCalibrationFile) and prints a FingerCalibrateReport as JSON with the fit residuals.
// Exit 0 when every sensor was fitted and the file written; 1 otherwise (nothing is written).
#include <ctime>
#include <fstream>
#include <iostream>
#include <map>

#include "cli.h"
#include "finger_sensing.pb.h"
#include "json_print.h"
#include "proxfusion/finger_sensing/calibration.h"
#include "proxfusion/finger_sensing/fit.h"

namespace proxfusion::cli {

namespace fs = finger_sensing;

namespace {

std::vector<std::string> leading_comments(const std::string& path) {
  std::vector<std::string> lines;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line) && !line.empty() && line[0] == '#') lines.push_back(line);
  return lines;
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  char text[32];
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

constexpr const char* kUsage =
    "usage: proxfusion finger-calibrate SAMPLES --out FILE [--fit-base] [--surface NAME] [--note TEXT]...\n"
    "         [--noise-floor-sigmas K] [--min-noise-floor N] [--default-noise-floor N]\n"
    "  fits Equation 1 per sensor, writes FILE and prints the fit as JSON; exit 1 (nothing written) when a\n"
    "  sensor cannot be fitted. SAMPLES: CSV 'sensor,distance_m,count', distance_m 'base' for readings with\n"
    "  nothing in front\n";

// A noise floor option in counts (the board's counts are 16-bit).
double counts_option(Args& args, const std::string& name, double fallback) {
  const std::string text = take_option(args, name, "");
  return text.empty() ? fallback : to_number(name, text, 0.0, 65535.0);
}

int run_finger_calibrate(Args args) {
  const std::string out_path = take_option(args, "--out", "");
  fs::FitOptions options;
  options.fit_base = take_flag(args, "--fit-base");
  const std::string surface = take_option(args, "--surface", "reference");
  const std::string sigmas = take_option(args, "--noise-floor-sigmas", "");
  if (!sigmas.empty()) options.noise_floor_sigmas = to_number("--noise-floor-sigmas", sigmas, 0.0, 100.0);
  options.min_noise_floor = counts_option(args, "--min-noise-floor", options.min_noise_floor);
  options.default_noise_floor = counts_option(args, "--default-noise-floor", options.default_noise_floor);
  std::vector<std::string> notes;
  for (const std::string& note : take_repeated_option(args, "--note")) notes.push_back("# " + note);
  expect_positional(args, 1, "SAMPLES");
  if (out_path.empty()) throw UsageError("--out FILE is required");
  const std::string samples_path = args[0];
  check_readable_file(samples_path);
  const std::vector<fs::CalibrationSample> samples = fs::read_samples_file(samples_path);

  std::map<int, std::vector<std::pair<double, double>>> distance_samples;
  std::map<int, std::vector<double>> base_samples;
  for (const fs::CalibrationSample& sample : samples) {
    if (sample.distance_m) {
      distance_samples[sample.sensor].emplace_back(fs::to_centimetres(*sample.distance_m), sample.count);
    } else {
      base_samples[sample.sensor].push_back(sample.count);
    }
  }

  pb::FingerCalibrateReport report;
  report.set_samples_file(samples_path);
  report.set_output_file(out_path);
  fs::FingerCalibration calibration;
  calibration.surface = surface;
  calibration.source = "proxfusion finger-calibrate " + samples_path + " (" + utc_now() + ")";
  bool all_ok = true;
  double ss_counts = 0.0, ss_cm = 0.0;
  size_t n_counts = 0, n_cm = 0;
  for (int i = 0; i < fs::kSensors; ++i) {
    const fs::SensorFit fit = fs::fit_sensor(distance_samples[i], base_samples[i], options);
    pb::FingerCalibrateReport::Sensor* entry = report.add_sensors();
    entry->set_sensor(static_cast<uint32_t>(i));
    entry->set_ok(fit.ok);
    if (!fit.ok) {
      entry->set_message(distance_samples[i].empty() ? "no samples for this sensor" : fit.message);
      all_ok = false;
      continue;
    }
    calibration.sensors[i] = fit.calibration;
    entry->set_a(fit.calibration.a);
    entry->set_b(fit.calibration.b);
    entry->set_c(fit.calibration.c);
    entry->set_c_fitted(fit.c_fitted);
    entry->set_noise_floor(fit.calibration.noise_floor);
    entry->set_samples(static_cast<uint32_t>(fit.samples));
    entry->set_excluded_samples(static_cast<uint32_t>(fit.excluded));
    entry->set_base_samples(static_cast<uint32_t>(fit.base_samples));
    entry->set_base_spread(fit.base_spread);
    entry->set_rms_residual_counts(fit.rms_counts);
    entry->set_rms_residual_cm(fit.rms_cm);
    entry->set_max_residual_cm(fit.max_cm);
    entry->set_iterations(static_cast<uint32_t>(fit.iterations));
    ss_counts += fit.rms_counts * fit.rms_counts * fit.samples;
    n_counts += fit.samples;
    const size_t in_range = fit.samples - std::min(fit.samples, fit.excluded);
    ss_cm += fit.rms_cm * fit.rms_cm * in_range;
    n_cm += in_range;
  }
  report.set_rms_residual_counts(n_counts ? std::sqrt(ss_counts / n_counts) : 0.0);
  report.set_rms_residual_cm(n_cm ? std::sqrt(ss_cm / n_cm) : 0.0);

  if (all_ok) {
    std::vector<std::string> header = {
        fs::kCalibrationFileHeader,
        "# Written by `proxfusion finger-calibrate " + samples_path + " --out " + out_path + "` on " + utc_now() + ".",
        "# RMS residuals over every sensor: " + std::to_string(report.rms_residual_counts()) + " counts, " +
            std::to_string(report.rms_residual_cm()) + " cm."};
    header.insert(header.end(), notes.begin(), notes.end());
    const std::vector<std::string> comments = leading_comments(samples_path);
    if (!comments.empty()) header.push_back("# From the samples file:");
    for (const std::string& line : comments) header.push_back("#   " + line.substr(1));
    fs::save_calibration_file(calibration, out_path, header);
  }
  report.set_ok(all_ok);
  std::cout << to_json(report);
  if (!all_ok) std::cerr << "proxfusion finger-calibrate: some sensors could not be fitted; nothing written\n";
  return all_ok ? 0 : 1;
}

}  // namespace

const Command kFingerCalibrateCommand = {"finger-calibrate",
                                         "fit the finger sensors' Equation 1 constants from distance/count samples",
                                         kUsage, run_finger_calibrate};

}  // namespace proxfusion::cli
