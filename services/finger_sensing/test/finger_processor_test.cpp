// One paired sample -> distances, contacts, the sensor poses S0-S15 and the proximity points.
#include <gtest/gtest.h>

#include <cmath>

#include "proxfusion/finger_sensing/finger_processor.h"
#include "proxfusion/finger_sensing/scan.h"
#include "synthetic.h"

namespace proxfusion::finger_sensing {
namespace {

using testing::Box;
using testing::kSamplePeriodNs;

struct Rig {
  std::array<SensorModel, kSensors> models = draw_sensor_models(3);
  ProcessorSettings settings;
  FingerCalibration calibration;
  Rig() {
    for (int i = 0; i < kSensors; ++i) calibration.sensors[i] = calibration_of(models[i]);
  }
  PairedSample sample(StampNs stamp, const Isometry3& X_BaseTool, double width, const Counts& counts) const {
    PairedSample s;
    s.raw.stamp = stamp;
    s.raw.sequence = static_cast<uint32_t>(stamp / kSamplePeriodNs);
    s.raw.counts = counts;
    s.X_BaseTool = X_BaseTool;
    s.width = width;
    s.arm_stamp = stamp;
    return s;
  }
};

TEST(FingerProcessor, SensorPosesAreTheGripperModelsAtTheSampleTime) {
  Rig rig;
  FingerProcessor processor(rig.settings, rig.calibration);
  const Isometry3 X_BaseTool = robot::tool_pose_pointing_down(Vector3(0.6, -0.1, 0.2), 0.7);
  FingerReading reading;
  Counts counts{};
  for (int i = 0; i < kSensors; ++i) counts[i] = static_cast<uint32_t>(rig.models[i].c);
  processor.process(rig.sample(kSamplePeriodNs, X_BaseTool, 0.06, counts), &reading);
  const auto expected = robot::sensor_poses(rig.settings.geometry, X_BaseTool, 0.06);
  for (int i = 0; i < kSensors; ++i) {
    EXPECT_TRUE(reading.X_BaseSensor[i].isApprox(expected[i], 1e-12)) << i;
    EXPECT_FALSE(reading.valid[i]);
    EXPECT_EQ(reading.distance_m[i], kNotInRange);
    EXPECT_FALSE(reading.contact[i]);
  }
  EXPECT_DOUBLE_EQ(reading.gripper_width, 0.06);
  std::vector<ProximityPoint> points;
  append_proximity_points(reading, &points);
  EXPECT_TRUE(points.empty());
}

TEST(FingerProcessor, PointsLieAtTheDistanceAlongEachSensorsAxis) {
  Rig rig;
  FingerProcessor processor(rig.settings, rig.calibration);
  const Isometry3 X_BaseTool = robot::tool_pose_pointing_down(Vector3(0.5, 0.0, 0.3), -0.3);
  Counts counts{};
  std::array<double, kSensors> truth_m{};
  for (int i = 0; i < kSensors; ++i) {
    truth_m[i] = 0.004 + 0.002 * i;  // 4 mm .. 34 mm
    counts[i] = static_cast<uint32_t>(std::lround(count_at_cm(rig.calibration.sensors[i], to_centimetres(truth_m[i]))));
  }
  FingerReading reading;
  processor.process(rig.sample(kSamplePeriodNs, X_BaseTool, 0.08, counts), &reading);
  std::vector<ProximityPoint> points;
  append_proximity_points(reading, &points);
  ASSERT_EQ(points.size(), static_cast<size_t>(kSensors));
  for (int i = 0; i < kSensors; ++i) {
    ASSERT_TRUE(reading.valid[i]);
    EXPECT_NEAR(reading.distance_m[i], truth_m[i], 2e-5) << i;  // rounding of the count
    const Vector3 expected = reading.X_BaseSensor[i] * Vector3(0, 0, truth_m[i]);
    EXPECT_EQ(points[i].sensor, i);
    EXPECT_LT((points[i].p_Base - expected).norm(), 2e-5) << i;
  }
}

TEST(FingerProcessor, ClosingOnABoxFindsContactOnTheInnerSensorsThatFaceIt) {
  // The tool still, the gripper closing stop-and-go on a 3 cm box: the inner sensors travel
  // along their axes only through the width, which the processor takes from the gripper state.
  Rig rig;
  FingerProcessor processor(rig.settings, rig.calibration);
  const Isometry3 X_BaseTool = robot::tool_pose_pointing_down(Vector3(0.5, 0.0, 0.2), 0.0);
  // Tool z points down: the box spans 3..6 cm below the palm, 3 cm across the closing axis (base x).
  const Box box{Vector3(0.485, -0.02, 0.14), Vector3(0.515, 0.02, 0.17), 0.3};
  std::mt19937_64 rng(9);
  std::vector<double> widths;
  for (double w = 0.09; w > 0.026;) {
    const double target = std::max(0.026, w - 0.002);  // 2 mm steps of the opening at 20 mm/s
    while (w > target) widths.push_back(w = std::max(target, w - 0.0002));
    for (int k = 0; k < 15; ++k) widths.push_back(w);
  }
  std::array<std::optional<size_t>, kSensors> contact_at, truth_at;
  FingerReading reading;
  for (size_t k = 0; k < widths.size(); ++k) {
    const Counts counts = testing::counts_for(rig.models, rig.settings.geometry, X_BaseTool, widths[k], {box}, rng);
    processor.process(rig.sample(static_cast<StampNs>(k + 1) * kSamplePeriodNs, X_BaseTool, widths[k], counts),
                      &reading);
    const auto poses = robot::sensor_poses(rig.settings.geometry, X_BaseTool, widths[k]);
    for (int i = 0; i < kSensors; ++i) {
      const auto view = testing::view_of(box, poses[i]);
      if (view && view->distance_cm <= 0.0 && !truth_at[i]) truth_at[i] = k;
      if (reading.change[i] == ContactChange::kContact) contact_at[i] = k;
      if (reading.contact[i]) {
        EXPECT_EQ(reading.distance_m[i], 0.0);
        EXPECT_TRUE(reading.valid[i]);
      }
    }
  }
  for (int i = 0; i < kSensors; ++i) {
    const bool faces_box = !robot::is_tip(i) && robot::row_index(i) >= 1 && robot::row_index(i) <= 3;
    EXPECT_EQ(contact_at[i].has_value(), faces_box) << "sensor " << i;
    if (!faces_box || !contact_at[i]) continue;
    ASSERT_TRUE(truth_at[i].has_value());
    // Each pad moves half the change of width: the pads touch the box at a width of 3 cm. The
    // onset, read back as the width at its time, is there within two samples of travel (0.2 mm
    // of width a sample).
    EXPECT_TRUE(processor.detector(i).in_contact()) << i;
    EXPECT_GE(*contact_at[i], *truth_at[i]) << i;
    const double onset = static_cast<double>(processor.detector(i).last_contact().onset_stamp) / kSamplePeriodNs - 1.0;
    const size_t before = static_cast<size_t>(std::floor(onset));
    const double width_at_onset =
        widths[before] + (onset - before) * (widths[std::min(before + 1, widths.size() - 1)] - widths[before]);
    EXPECT_NEAR(width_at_onset, 0.030, 0.0004) << "sensor " << i;
  }
}

TEST(FingerProcessor, LoweringOntoTheTableFindsContactOnTheTipSensors) {
  Rig rig;
  FingerProcessor processor(rig.settings, rig.calibration);
  const Box table{Vector3(-1.0, -1.0, -0.05), Vector3(1.0, 1.0, 0.0), 0.6};
  std::mt19937_64 rng(10);
  FingerReading reading;
  // Tips start 4 cm above the table and go down at 10 mm/s to 1.5 mm into the pads.
  const double start_z = rig.settings.geometry.finger_length + 0.04;
  std::optional<double> contact_height[2];
  for (int k = 0; k < 420; ++k) {
    const double z = start_z - 1e-4 * k;
    const Isometry3 X_BaseTool = robot::tool_pose_pointing_down(Vector3(0.4, 0.1, z), 0.2);
    const Counts counts = testing::counts_for(rig.models, rig.settings.geometry, X_BaseTool, 0.05, {table}, rng);
    processor.process(rig.sample(static_cast<StampNs>(k + 1) * kSamplePeriodNs, X_BaseTool, 0.05, counts), &reading);
    for (int tip : {robot::kLeftTip, robot::kRightTip}) {
      if (reading.change[tip] == ContactChange::kContact) contact_height[tip == robot::kRightTip] = z;
    }
    for (int i = 0; i < kSensors; ++i) {
      if (!robot::is_tip(i)) {
        EXPECT_FALSE(reading.valid[i]) << "the inner sensors look across, above the table";
      }
    }
  }
  for (int f = 0; f < 2; ++f) {
    ASSERT_TRUE(contact_height[f].has_value()) << f;
    const int tip = f ? robot::kRightTip : robot::kLeftTip;
    // The event's onset: the pad reached the table (tool at finger_length above it).
    const ContactEvent& event = processor.detector(tip).last_contact();
    EXPECT_NEAR(static_cast<double>(event.onset_stamp) / kSamplePeriodNs - 1.0, 400.0, 2.0) << "tip " << tip;
    // Decided within a millimetre of further travel.
    EXPECT_GT(*contact_height[f], rig.settings.geometry.finger_length - 0.001);
  }
}

TEST(ScanAccumulator, KeepsThePointsOfEverySampleWhileActive) {
  Rig rig;
  FingerProcessor processor(rig.settings, rig.calibration);
  Counts counts{};
  for (int i = 0; i < kSensors; ++i) {
    counts[i] = i < 3 ? static_cast<uint32_t>(count_at_cm(rig.calibration.sensors[i], 2.0))
                      : static_cast<uint32_t>(rig.models[i].c);
  }
  FingerReading reading;
  ScanAccumulator scan(5);
  processor.process(rig.sample(kSamplePeriodNs, Isometry3::Identity(), 0.05, counts), &reading);
  EXPECT_EQ(scan.add(reading), 0u) << "not started: nothing kept";
  EXPECT_TRUE(scan.points().empty());
  scan.start("a");
  EXPECT_EQ(scan.add(reading), 0u);
  EXPECT_EQ(scan.points().size(), 3u);
  EXPECT_EQ(scan.add(reading), 1u) << "max 5 points";
  EXPECT_EQ(scan.points().size(), 5u);
  EXPECT_EQ(scan.sample_count(), 2u);
  scan.stop();
  scan.add(reading);
  EXPECT_EQ(scan.sample_count(), 2u);
  EXPECT_TRUE(scan.exists());
  scan.start("b");
  EXPECT_TRUE(scan.points().empty());
  EXPECT_EQ(scan.id(), "b");
}

}  // namespace
}  // namespace proxfusion::finger_sensing
