// Equation 1, its inverse, the "nothing in range" rule, metres at the edge, and the calibration file.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "proxfusion/common/config.h"
#include "proxfusion/finger_sensing/calibration.h"

namespace proxfusion::finger_sensing {
namespace {

SensorCalibration make(double a, double b, double c, double floor = 40.0) {
  SensorCalibration cal;
  cal.a = a;
  cal.b = b;
  cal.c = c;
  cal.noise_floor = floor;
  return cal;
}

TEST(Equation1, AndItsInverseRoundTrip) {
  for (const SensorCalibration& cal :
       {make(18000, 0.35, 2200), make(17280, 0.34, 1800), make(18720, 0.36, 2600), make(500, 0.8, 100)}) {
    for (double x = 0.0; x <= 6.0; x += 0.125) {
      const double y = count_at_cm(cal, x);
      EXPECT_NEAR(equation1_cm(cal, y), x, 1e-9) << "a " << cal.a << " b " << cal.b << " x " << x;
      EXPECT_NEAR(count_at_cm(cal, equation1_cm(cal, y)), y, 1e-7 * y);
    }
  }
}

TEST(Equation1, IsThePapersFormula) {
  // x = (log(y - c) - log a) / log b, spelled out once here against the implementation.
  const SensorCalibration cal = make(18000, 0.35, 2200);
  const double y = 6000.0;
  EXPECT_DOUBLE_EQ(equation1_cm(cal, y), (std::log(y - 2200.0) - std::log(18000.0)) / std::log(0.35));
}

TEST(DistanceM, ConvertsCentimetresToMetresAtTheEdge) {
  const SensorCalibration cal = make(18000, 0.35, 2200);
  EXPECT_NEAR(*distance_m(cal, count_at_cm(cal, 2.5)), 0.025, 1e-12);
  EXPECT_NEAR(*distance_m(cal, count_at_cm(cal, 0.4)), 0.004, 1e-12);
  EXPECT_DOUBLE_EQ(to_metres(1.0), 0.01);
  EXPECT_DOUBLE_EQ(to_centimetres(0.01), 1.0);
}

TEST(DistanceM, CountsAtOrBelowBasePlusNoiseFloorMeanNothingInRange) {
  const SensorCalibration cal = make(18000, 0.35, 2200, 40);
  for (double y : {0.0, 1000.0, 2199.0, 2200.0, 2200.5, 2239.0, 2240.0, std::nan("")}) {
    EXPECT_FALSE(distance_m(cal, y).has_value()) << y;
    EXPECT_FALSE(in_range(cal, y)) << y;
  }
  ASSERT_TRUE(distance_m(cal, 2240.5).has_value());
  EXPECT_TRUE(std::isfinite(*distance_m(cal, 2240.5)));
  EXPECT_GT(*distance_m(cal, 2240.5), 0.05);  // just above the floor: about 5.8 cm
}

TEST(DistanceM, ABrighterOrCompressedReadingIsOnThePad) {
  const SensorCalibration cal = make(18000, 0.35, 2200);
  EXPECT_DOUBLE_EQ(*distance_m(cal, 2200 + 18000 + 5000), 0.0);
  EXPECT_DOUBLE_EQ(*distance_m(cal, 65535), 0.0);
}

std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "/finger_calibration_test_" + name + ".textproto";
}

TEST(CalibrationFile, SavesAndLoadsEverySensor) {
  FingerCalibration cal;
  cal.surface = "mug";
  cal.source = "test";
  for (int i = 0; i < kSensors; ++i) cal.sensors[i] = make(17000 + 10 * i, 0.34 + 0.001 * i, 1800 + 50 * i, 30 + i);
  cal.sensors[3].fit_samples = 125;
  cal.sensors[3].fit_rms_cm = 0.05;
  const std::string path = temp_path("roundtrip");
  save_calibration_file(cal, path, {kCalibrationFileHeader, "# a test"});
  const FingerCalibration loaded = load_calibration_file(path);
  EXPECT_EQ(loaded.surface, "mug");
  EXPECT_EQ(loaded.source, "test");
  for (int i = 0; i < kSensors; ++i) {
    EXPECT_DOUBLE_EQ(loaded.sensors[i].a, cal.sensors[i].a);
    EXPECT_DOUBLE_EQ(loaded.sensors[i].b, cal.sensors[i].b);
    EXPECT_DOUBLE_EQ(loaded.sensors[i].c, cal.sensors[i].c);
    EXPECT_DOUBLE_EQ(loaded.sensors[i].noise_floor, cal.sensors[i].noise_floor);
  }
  EXPECT_EQ(loaded.sensors[3].fit_samples, 125u);
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, kCalibrationFileHeader);
}

std::string sixteen_sensors_except(int skip, const std::string& extra = "") {
  std::string text;
  for (int i = 0; i < kSensors; ++i) {
    if (i == skip) continue;
    text += "sensor { sensor: " + std::to_string(i) + " a: 18000 b: 0.35 c: 2000 }\n";
  }
  return text + extra;
}

void expect_load_error(const std::string& name, const std::string& text, const std::string& expected) {
  const std::string path = temp_path(name);
  std::ofstream(path) << text;
  try {
    load_calibration_file(path);
    ADD_FAILURE() << name << ": loaded";
  } catch (const ConfigError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find(expected), std::string::npos) << what;
  }
}

TEST(CalibrationFile, RejectsMissingDuplicateAndImpossibleSensors) {
  expect_load_error("missing", sixteen_sensors_except(9), "no entry for sensor 9");
  expect_load_error("duplicate", sixteen_sensors_except(-1, "sensor { sensor: 4 a: 1 b: 0.3 c: 1 }\n"),
                    "sensor 4 is listed twice");
  expect_load_error("b_one", sixteen_sensors_except(2, "sensor { sensor: 2 a: 18000 b: 1 c: 2000 }\n"), "must be < 1");
  expect_load_error("a_zero", sixteen_sensors_except(2, "sensor { sensor: 2 a: 0 b: 0.3 c: 2000 }\n"), "sensor[15].a");
  expect_load_error("index", sixteen_sensors_except(-1, "sensor { sensor: 16 a: 1 b: 0.3 c: 1 }\n"),
                    "sensor[16].sensor");
  expect_load_error("no_c", sixteen_sensors_except(0, "sensor { sensor: 0 a: 18000 b: 0.3 }\n"), "is required");
}

TEST(CalibrationFile, TheShippedFileLoads) {
  const FingerCalibration cal =
      load_calibration_file(std::string(PROXFUSION_SOURCE_DIR) + "/deploy/config/finger_calibration.textproto");
  for (int i = 0; i < kSensors; ++i) {
    // The ranges of the simulated sensors the file was fitted to (robot_sim's FingerSensorModel:
    // a = 18000 +- 4 %, b = 0.30 +- 0.01 per cm, seen through the sensors' 8-degree cone).
    EXPECT_NEAR(cal.sensors[i].a, 18000, 0.08 * 18000) << i;
    EXPECT_NEAR(cal.sensors[i].b, 0.295, 0.02) << i;
    EXPECT_GE(cal.sensors[i].c, 1780) << i;
    EXPECT_LE(cal.sensors[i].c, 2620) << i;
  }
}

}  // namespace
}  // namespace proxfusion::finger_sensing
