#include "proxfusion/robot_sim/finger_sensor_model.h"

#include <gtest/gtest.h>

namespace proxfusion::sim {
namespace {

std::vector<std::optional<RayReturn>> flat_surface(double distance, double reflectivity, int rays = 7) {
  return std::vector<std::optional<RayReturn>>(rays, RayReturn{distance, reflectivity, 1.0});
}

// Approach a flat surface at constant speed and press into it: the rate of change of the count
// is largest at contact (x = 0) for every reflectivity - the inflection contact detection uses.
TEST(FingerSensorModel, RateOfChangePeaksAtContactForEveryReflectivity) {
  const FingerSensorModel model{pb::FingerSensorModel()};
  for (double r : {0.1, 0.2, 0.4, 0.8, 1.0, 1.5}) {
    double best_rate = -1, best_x = 1;
    for (double x = 0.04; x > -0.004; x -= 0.0001) {
      const double rate =
          model.expected_count(3, flat_surface(x - 0.0001, r)) - model.expected_count(3, flat_surface(x, r));
      if (rate > best_rate) {
        best_rate = rate;
        best_x = x;
      }
    }
    EXPECT_NEAR(best_x, 0.0, 0.00015) << "reflectivity " << r;
  }
}

// The reference surface (the brightest the sensors meet) stays above 3 sigma of the base noise to
// about 5.5 cm and is lost in it from 6 cm; darker surfaces are lost sooner.
TEST(FingerSensorModel, CountsFallBelowTheNoiseFloorBeyondAboutFiveCentimetres) {
  pb::FingerSensorModel config;
  const FingerSensorModel model{config};
  const double floor = 3.0 * config.noise_base();
  for (int sensor = 0; sensor < robot::kSensorCount; ++sensor) {
    const double c = model.parameters(sensor).c;
    EXPECT_LT(model.expected_count(sensor, flat_surface(0.06, 1.0)) - c, floor) << sensor;
    EXPECT_GT(model.expected_count(sensor, flat_surface(0.05, 1.0)) - c, floor) << sensor;
    EXPECT_LT(model.expected_count(sensor, flat_surface(0.05, 0.4)) - c, floor) << sensor;
  }
  EXPECT_NEAR(model.max_range(), 0.06, 0.01);
}

TEST(FingerSensorModel, NothingInViewReadsTheBaseValueWithNoise) {
  const FingerSensorModel model{pb::FingerSensorModel()};
  std::mt19937_64 rng(3);
  const std::vector<std::optional<RayReturn>> nothing(7);
  double sum = 0, sum_sq = 0;
  const int n = 2000;
  for (int k = 0; k < n; ++k) {
    const double y = model.sample(5, nothing, rng);
    sum += y;
    sum_sq += y * y;
  }
  const double mean = sum / n, sd = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_NEAR(mean, model.parameters(5).c, 1.0);
  EXPECT_NEAR(sd, 8.0, 1.0);
}

TEST(FingerSensorModel, SensorsDifferButTheBoardIsReproducible) {
  const FingerSensorModel a{pb::FingerSensorModel()}, b{pb::FingerSensorModel()};
  EXPECT_NE(a.parameters(0).c, a.parameters(1).c);
  EXPECT_EQ(a.parameters(4).a, b.parameters(4).a);
  EXPECT_GE(a.parameters(4).c, 1800);
  EXPECT_LE(a.parameters(4).c, 2600);
}

TEST(FingerSensorModel, DarkerAndObliqueSurfacesGiveLessSignal) {
  const FingerSensorModel model{pb::FingerSensorModel()};
  const double bright = model.expected_count(0, flat_surface(0.01, 1.0));
  const double dark = model.expected_count(0, flat_surface(0.01, 0.2));
  std::vector<std::optional<RayReturn>> oblique(7, RayReturn{0.01, 1.0, 0.5});
  EXPECT_GT(bright, dark);
  EXPECT_GT(bright, model.expected_count(0, oblique));
}

}  // namespace
}  // namespace proxfusion::sim
