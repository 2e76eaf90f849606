// The fit of a, b, c from readings at known distances, and the samples file.
#include <gtest/gtest.h>

#include <fstream>

#include "proxfusion/finger_sensing/fit.h"
#include "proxfusion/finger_sensing/sensor_model.h"

namespace proxfusion::finger_sensing {
namespace {

struct Samples {
  std::vector<std::pair<double, double>> distance_cm_count;
  std::vector<double> base;
};

// As a calibration session would record them (and finger_model_samples does): 5 readings every
// 2.5 mm from 0 to 6 cm on the reference surface, and 10 with nothing in front.
Samples record(const SensorModel& model, std::mt19937_64& rng, int base_readings = 10) {
  Samples out;
  for (int k = 0; k < base_readings; ++k) out.base.push_back(draw_count(model, std::nullopt, rng));
  for (int step = 0; step <= 24; ++step) {
    const double x_cm = 0.25 * step;
    for (int k = 0; k < 5; ++k) out.distance_cm_count.emplace_back(x_cm, draw_count(model, SurfaceView{x_cm}, rng));
  }
  return out;
}

// Stated tolerances. Over these 80 synthetic sensors the worst errors were a 0.45 %, b 0.0014 /cm,
// c 6.2 counts from the base readings and 4.7 counts fitted: a within 1.5 %, b within 0.003 /cm;
// c within 10 counts from 10 base readings (4 sigma of their mean at sigma 8) and within 15 when
// fitted without base readings.
constexpr double kATolerance = 0.015;
constexpr double kBTolerance = 0.003;
constexpr double kCFromBaseTolerance = 10.0;
constexpr double kCFittedTolerance = 15.0;

TEST(Fit, RecoversABCFromNoisySyntheticSamples) {
  double worst_a = 0, worst_b = 0, worst_c = 0;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const auto models = draw_sensor_models(seed);
    std::mt19937_64 rng(seed + 100);
    for (int i = 0; i < kSensors; ++i) {
      const Samples samples = record(models[i], rng);
      const SensorFit fit = fit_sensor(samples.distance_cm_count, samples.base);
      ASSERT_TRUE(fit.ok) << fit.message;
      EXPECT_FALSE(fit.c_fitted);
      EXPECT_NEAR(fit.calibration.a / models[i].a, 1.0, kATolerance) << "seed " << seed << " sensor " << i;
      EXPECT_NEAR(fit.calibration.b, models[i].b, kBTolerance) << "seed " << seed << " sensor " << i;
      EXPECT_NEAR(fit.calibration.c, models[i].c, kCFromBaseTolerance) << "seed " << seed << " sensor " << i;
      EXPECT_LT(fit.rms_cm, 0.15);
      worst_a = std::max(worst_a, std::abs(fit.calibration.a / models[i].a - 1.0));
      worst_b = std::max(worst_b, std::abs(fit.calibration.b - models[i].b));
      worst_c = std::max(worst_c, std::abs(fit.calibration.c - models[i].c));
    }
  }
  std::cout << "worst over 80 sensors: a " << 100 * worst_a << " %, b " << worst_b << " /cm, c " << worst_c
            << " counts\n";
}

TEST(Fit, RecoversCTooWithoutBaseReadings) {
  double worst_c = 0;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const auto models = draw_sensor_models(seed);
    std::mt19937_64 rng(seed + 200);
    for (int i = 0; i < kSensors; ++i) {
      const Samples samples = record(models[i], rng, 0);
      const SensorFit fit = fit_sensor(samples.distance_cm_count, samples.base);
      ASSERT_TRUE(fit.ok) << fit.message;
      EXPECT_TRUE(fit.c_fitted);
      EXPECT_NEAR(fit.calibration.a / models[i].a, 1.0, kATolerance) << "seed " << seed << " sensor " << i;
      EXPECT_NEAR(fit.calibration.b, models[i].b, kBTolerance) << "seed " << seed << " sensor " << i;
      EXPECT_NEAR(fit.calibration.c, models[i].c, kCFittedTolerance) << "seed " << seed << " sensor " << i;
      worst_c = std::max(worst_c, std::abs(fit.calibration.c - models[i].c));
    }
  }
  std::cout << "worst fitted c over 80 sensors: " << worst_c << " counts\n";
}

TEST(Fit, ReportsResidualsAndTheNoiseFloorFromTheBaseSpread) {
  SensorModel model;
  std::mt19937_64 rng(3);
  const Samples samples = record(model, rng);
  const SensorFit fit = fit_sensor(samples.distance_cm_count, samples.base);
  ASSERT_TRUE(fit.ok);
  EXPECT_EQ(fit.samples, 125u);
  EXPECT_EQ(fit.base_samples, 10u);
  EXPECT_GT(fit.rms_counts, 0.0);
  EXPECT_GT(fit.rms_cm, 0.0);
  EXPECT_GE(fit.max_cm, fit.rms_cm);
  EXPECT_NEAR(fit.base_spread, 8.0, 5.0);
  EXPECT_DOUBLE_EQ(fit.calibration.noise_floor, std::max(50.0, 6.0 * fit.base_spread));
}

TEST(Fit, LeavesSaturatedReadingsOut) {
  SensorModel model;
  std::mt19937_64 rng(4);
  Samples samples = record(model, rng);
  samples.distance_cm_count.emplace_back(0.0, 65535.0);
  samples.distance_cm_count.emplace_back(0.0, 65535.0);
  const SensorFit fit = fit_sensor(samples.distance_cm_count, samples.base);
  ASSERT_TRUE(fit.ok);
  EXPECT_EQ(fit.samples, 125u);
  EXPECT_NEAR(fit.calibration.a / model.a, 1.0, kATolerance);
}

TEST(Fit, RefusesTooFewDistances) {
  const SensorFit one_distance = fit_sensor({{1.0, 8000}, {1.0, 8010}, {1.0, 7990}}, {2000, 2001});
  EXPECT_FALSE(one_distance.ok);
  EXPECT_NE(one_distance.message.find("distinct distances"), std::string::npos);
  EXPECT_FALSE(fit_sensor({}, {}).ok);
  // Flat readings: nothing to fit above the base.
  EXPECT_FALSE(fit_sensor({{0.0, 2000}, {1.0, 2001}, {2.0, 1999}, {3.0, 2000}}, {2000, 2000}).ok);
}

std::string write(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/finger_samples_" + name + ".csv";
  std::ofstream(path) << text;
  return path;
}

TEST(SamplesFile, ReadsDistancesAndBaseReadings) {
  const auto samples = read_samples_file(
      write("good", "# a comment\n\nsensor,distance_m,count\n3,0.0125,6021\n3,base,2210\n 15 , 0 , 20000 \n"));
  ASSERT_EQ(samples.size(), 3u);
  EXPECT_EQ(samples[0].sensor, 3);
  EXPECT_DOUBLE_EQ(*samples[0].distance_m, 0.0125);
  EXPECT_DOUBLE_EQ(samples[0].count, 6021);
  EXPECT_FALSE(samples[1].distance_m.has_value());
  EXPECT_EQ(samples[2].sensor, 15);
}

TEST(SamplesFile, NamesTheLineOfABadSample) {
  const std::pair<std::string, std::string> cases[] = {
      {"sensor,distance,count\n", ":1: expected the header"},
      {"sensor,distance_m,count\n16,0.01,5000\n", ":2: sensor must be"},
      {"sensor,distance_m,count\n1,-0.01,5000\n", ":2: distance_m must be"},
      {"sensor,distance_m,count\n1,0.01,70000\n", ":2: count must be"},
      {"sensor,distance_m,count\n1,0.01\n", ":2: expected 3 fields"},
      {"# only a comment\n", "no header line"},
  };
  int k = 0;
  for (const auto& [text, expected] : cases) {
    try {
      read_samples_file(write("bad" + std::to_string(k++), text));
      ADD_FAILURE() << text;
    } catch (const std::runtime_error& error) {
      EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
    }
  }
}

}  // namespace
}  // namespace proxfusion::finger_sensing
