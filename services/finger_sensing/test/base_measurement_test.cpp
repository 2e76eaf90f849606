// The base value c as the mean of N readings with nothing in front of the sensor.
#include <gtest/gtest.h>

#include "proxfusion/finger_sensing/base_measurement.h"
#include "proxfusion/finger_sensing/sensor_model.h"

namespace proxfusion::finger_sensing {
namespace {

std::array<bool, kSensors> all() {
  std::array<bool, kSensors> mask;
  mask.fill(true);
  return mask;
}

TEST(BaseMeasurement, IsTheMeanAndSpreadOfTheNextNReadings) {
  const auto models = draw_sensor_models(5);
  std::mt19937_64 rng(6);
  BaseMeasurement base;
  base.start(10, all());
  std::optional<BaseResult> result;
  int fed = 0;
  std::array<double, kSensors> sums{};
  while (!result) {
    Counts counts;
    for (int i = 0; i < kSensors; ++i) sums[i] += counts[i] = draw_count(models[i], std::nullopt, rng);
    result = base.add(counts);
    ++fed;
  }
  EXPECT_EQ(fed, 10);
  EXPECT_FALSE(base.active());
  ASSERT_TRUE(result->ok) << result->message;
  for (int i = 0; i < kSensors; ++i) {
    EXPECT_DOUBLE_EQ(result->mean[i], sums[i] / 10.0);
    EXPECT_NEAR(result->mean[i], models[i].c, 10.0);  // 10 readings of sigma 8
    EXPECT_GT(result->spread[i], 2.0);
    EXPECT_LT(result->spread[i], 16.0);
  }
}

TEST(BaseMeasurement, MeasuresOnlyTheSelectedSensors) {
  BaseMeasurement base;
  std::array<bool, kSensors> mask{};
  mask[3] = mask[12] = true;
  base.start(2, mask);
  Counts counts;
  counts.fill(2000);
  ASSERT_FALSE(base.add(counts));
  counts.fill(2010);
  const auto result = base.add(counts);
  ASSERT_TRUE(result);
  EXPECT_TRUE(result->measured[3]);
  EXPECT_FALSE(result->measured[4]);
  EXPECT_DOUBLE_EQ(result->mean[12], 2005.0);
  EXPECT_DOUBLE_EQ(result->mean[4], 0.0);

  FingerCalibration before;
  const FingerCalibration after = apply_base(before, *result, 5.0, 30.0);
  EXPECT_DOUBLE_EQ(after.sensors[3].c, 2005.0);
  EXPECT_DOUBLE_EQ(after.sensors[3].noise_floor, std::max(30.0, 5.0 * result->spread[3]));
  EXPECT_EQ(after.sensors[3].base_samples, 2u);
  EXPECT_DOUBLE_EQ(after.sensors[4].c, before.sensors[4].c);
}

TEST(BaseMeasurement, RefusesWhenASensorIsSaturated) {
  BaseMeasurement base;
  base.start(1, all());
  Counts counts;
  counts.fill(2000);
  counts[7] = kMaxCount;
  const auto result = base.add(counts);
  ASSERT_TRUE(result);
  EXPECT_FALSE(result->ok);
  EXPECT_NE(result->message.find("sensor 7"), std::string::npos);
}

TEST(BaseMeasurement, IgnoresReadingsWhenNotStarted) {
  BaseMeasurement base;
  Counts counts{};
  EXPECT_FALSE(base.add(counts));
  base.start(3, all());
  base.cancel();
  EXPECT_FALSE(base.add(counts));
}

}  // namespace
}  // namespace proxfusion::finger_sensing
