#include "proxfusion/finger_sensing/calibration.h"

#include <google/protobuf/text_format.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "finger_sensing.pb.h"
#include "proxfusion/common/config.h"
#include "proxfusion/common/durable_store.h"
#include "proxfusion/robot/proximity_model.h"

namespace proxfusion::finger_sensing {

double equation1_cm(const SensorCalibration& cal, double count) {
  return (std::log(count - cal.c) - std::log(cal.a)) / std::log(cal.b);
}

double count_at_cm(const SensorCalibration& cal, double x_cm) {
  // The shared forward model on the reference surface, with the free-space law on both sides of 0.
  return cal.c + robot::proximity_signal({cal.a, cal.b, cal.c}, 1.0, robot::SurfaceView{x_cm, 1.0, 1.0});
}

std::optional<double> distance_m(const SensorCalibration& cal, double count) {
  // Also false for NaN counts.
  if (!in_range(cal, count)) return std::nullopt;
  const double x_cm = equation1_cm(cal, count);
  if (!std::isfinite(x_cm)) return std::nullopt;
  return to_metres(std::max(0.0, x_cm));
}

FingerCalibration load_calibration_file(const std::string& path) {
  pb::FingerCalibrationFile file;
  const ConfigFile config = ConfigFile::load(path, &file);
  FingerCalibration out;
  out.surface = file.surface();
  out.source = file.source();
  std::array<bool, kSensors> seen{};
  for (int k = 0; k < file.sensor_size(); ++k) {
    const pb::FingerSensorCalibration& entry = file.sensor(k);
    const std::string at = "sensor[" + std::to_string(k) + "]";
    const uint32_t i = entry.sensor();
    if (seen[i]) config.fail(at + ".sensor", "sensor " + std::to_string(i) + " is listed twice");
    seen[i] = true;
    if (!(entry.b() < 1.0)) config.fail(at + ".b", "must be < 1 (the signal falls with distance)");
    SensorCalibration& cal = out.sensors[i];
    cal.a = entry.a();
    cal.b = entry.b();
    cal.c = entry.c();
    cal.noise_floor = entry.noise_floor();
    cal.fit_samples = entry.fit_samples();
    cal.fit_rms_counts = entry.fit_rms_counts();
    cal.fit_rms_cm = entry.fit_rms_cm();
    cal.base_samples = entry.base_samples();
    cal.base_spread = entry.base_spread();
  }
  for (int i = 0; i < kSensors; ++i) {
    if (!seen[i]) config.fail("sensor", "no entry for sensor " + std::to_string(i) + " (all 16 are needed)");
  }
  return out;
}

std::string calibration_to_text(const FingerCalibration& calibration, const std::vector<std::string>& header) {
  pb::FingerCalibrationFile file;
  file.set_surface(calibration.surface);
  if (!calibration.source.empty()) file.set_source(calibration.source);
  for (int i = 0; i < kSensors; ++i) {
    const SensorCalibration& cal = calibration.sensors[i];
    pb::FingerSensorCalibration* entry = file.add_sensor();
    entry->set_sensor(static_cast<uint32_t>(i));
    entry->set_a(cal.a);
    entry->set_b(cal.b);
    entry->set_c(cal.c);
    entry->set_noise_floor(cal.noise_floor);
    if (cal.fit_samples > 0) {
      entry->set_fit_samples(cal.fit_samples);
      entry->set_fit_rms_counts(cal.fit_rms_counts);
      entry->set_fit_rms_cm(cal.fit_rms_cm);
    }
    if (cal.base_samples > 0) {
      entry->set_base_samples(cal.base_samples);
      entry->set_base_spread(cal.base_spread);
    }
  }
  std::string body;
  google::protobuf::TextFormat::Printer printer;
  printer.PrintToString(file, &body);
  std::string text;
  for (const std::string& line : header) text += line + "\n";
  return text + body;
}

void save_calibration_file(const FingerCalibration& calibration, const std::string& path,
                           const std::vector<std::string>& header) {
  // Atomic and durable (fsync of the file and its folder): the calibration survives a crash
  // at any instant as the old or the new file.
  DurableStore(path).save_text(calibration_to_text(calibration, header));
}

}  // namespace proxfusion::finger_sensing
