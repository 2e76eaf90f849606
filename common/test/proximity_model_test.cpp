#include "proxfusion/robot/proximity_model.h"

#include <gtest/gtest.h>

#include <cmath>

#include "scene.pb.h"

namespace proxfusion::robot {
namespace {

TEST(ProximityModel, TheSimulatorsTruthIsTheSceneSchemasDefault) {
  const ProximityModel truth = simulator_truth();
  const pb::FingerSensorModel schema;
  EXPECT_EQ(truth.a, schema.a());
  EXPECT_EQ(truth.a_spread, schema.a_spread());
  EXPECT_EQ(truth.b, schema.b());
  EXPECT_EQ(truth.b_spread, schema.b_spread());
  EXPECT_EQ(truth.c_min, schema.c_min());
  EXPECT_EQ(truth.c_max, schema.c_max());
  EXPECT_EQ(truth.noise_base, schema.noise_base());
  EXPECT_EQ(truth.noise_relative, schema.noise_relative());
  EXPECT_EQ(truth.saturation, schema.saturation());
  EXPECT_EQ(truth.contact_slope, schema.contact_slope());
}

TEST(ProximityModel, TheTwoNamedParameterSetsDifferOnlyWhereTheyAreMeantTo) {
  // The processor's default decays more slowly than the simulated board (b 0.35 vs 0.30 per cm):
  // finger_sensing must not be tuned to the simulator's own constants.
  const ProximityModel truth = simulator_truth(), fallback = processor_default();
  EXPECT_NE(truth.b, fallback.b);
  EXPECT_EQ(truth.a, fallback.a);
  EXPECT_EQ(truth.c_min, fallback.c_min);
  EXPECT_EQ(truth.c_max, fallback.c_max);
}

TEST(ProximityModel, CountFollowsEquationOnesLawAboveTheBaseValue) {
  const ProximityModel model = processor_default();
  const ProximityConstants sensor{18000.0, 0.35, 2000.0};
  EXPECT_EQ(expected_count(sensor, model, std::nullopt), 2000.0);
  EXPECT_DOUBLE_EQ(expected_count(sensor, model, SurfaceView{2.0, 1.0, 1.0}), 2000.0 + 18000.0 * 0.35 * 0.35);
  // Reflectivity and incidence scale the signal, not the base value; negative ones give none.
  EXPECT_DOUBLE_EQ(expected_count(sensor, model, SurfaceView{2.0, 0.5, 0.5}), 2000.0 + 0.25 * 18000.0 * 0.35 * 0.35);
  EXPECT_EQ(expected_count(sensor, model, SurfaceView{2.0, 1.0, -0.2}), 2000.0);
}

TEST(ProximityModel, UnderContactTheCountRisesOnASlowerSlope) {
  const ProximityModel model = processor_default();
  const ProximityConstants sensor = nominal_constants(model);
  const auto count = [&](double x_cm) { return expected_count(sensor, model, SurfaceView{x_cm, 1.0, 1.0}); };
  const double approach = count(0.0) - count(0.1);  // the last 1 mm before contact
  const double pressed = count(-0.1) - count(0.0);  // the first 1 mm of compression
  EXPECT_GT(pressed, 0.0);
  EXPECT_NEAR(std::log(count(-0.1) - sensor.c) - std::log(count(0.0) - sensor.c),
              -model.contact_slope * 0.1 * std::log(model.b), 1e-12);
  EXPECT_LT(pressed, 0.5 * approach);
}

TEST(ProximityModel, ReadingsAreNoisyRoundedAndSaturated) {
  ProximityModel model = processor_default();
  const ProximityConstants sensor{18000.0, 0.35, 2000.0};
  std::mt19937_64 rng(3);
  double sum = 0.0;
  for (int k = 0; k < 2000; ++k) sum += draw_count(sensor, model, 2000.0, rng);
  EXPECT_NEAR(sum / 2000.0, 2000.0, 1.0);  // sigma 8
  EXPECT_DOUBLE_EQ(noise_sigma(sensor, model, 3000.0), 8.0 + 0.005 * 1000.0);
  model.saturation = 4000.0;
  EXPECT_EQ(draw_count(sensor, model, 1e6, rng), 4000u);
}

TEST(ProximityModel, ABoardIsReproducibleFromItsSeedAndItsSensorsDiffer) {
  const ProximityModel model = simulator_truth();
  const auto a = draw_board(model, 17), b = draw_board(model, 17), c = draw_board(model, 18);
  for (int i = 0; i < kSensorCount; ++i) {
    EXPECT_EQ(a[i].a, b[i].a);
    EXPECT_EQ(a[i].c, b[i].c);
    EXPECT_GE(a[i].c, model.c_min);
    EXPECT_LE(a[i].c, model.c_max);
    EXPECT_LE(std::abs(a[i].a / model.a - 1.0), model.a_spread);
    EXPECT_LE(std::abs(a[i].b - model.b), model.b_spread + 1e-15);
  }
  EXPECT_NE(a[0].c, a[1].c);
  EXPECT_NE(a[0].c, c[0].c);
}

}  // namespace
}  // namespace proxfusion::robot
