#include "proxfusion/robot/gripper_model.h"

#include <gtest/gtest.h>

namespace proxfusion::robot {
namespace {

TEST(GripperModel, InnerSensorsFaceEachOtherAcrossTheOpening) {
  const GripperGeometry g;
  const double width = 0.05;
  const Isometry3 s6 = sensor_pose_in_tool(g, 6, width);
  const Isometry3 s14 = sensor_pose_in_tool(g, 14, width);
  // Sensor 6 looking `width` ahead reaches sensor 14's pad.
  EXPECT_TRUE(measured_point(s6, width).isApprox(s14.translation(), 1e-12));
  EXPECT_TRUE(measured_point(s14, width).isApprox(s6.translation(), 1e-12));
  EXPECT_NEAR(s6.translation().z(), g.first_sensor_offset + 6 * g.sensor_spacing, 1e-12);
}

TEST(GripperModel, SensorZeroIsNearestThePalm) {
  const GripperGeometry g;
  for (int i = 1; i < 7; ++i) {
    EXPECT_GT(sensor_pose_in_tool(g, i, 0.04).translation().z(), sensor_pose_in_tool(g, i - 1, 0.04).translation().z());
  }
}

TEST(GripperModel, TipSensorsLookDownWhenTheGripperPointsDown) {
  const GripperGeometry g;
  const Isometry3 X_BT = tool_pose_pointing_down(Vector3(0.5, 0.1, 0.3), 0.4);
  const auto poses = sensor_poses(g, X_BT, 0.06);
  for (int tip : {kLeftTip, kRightTip}) {
    const Vector3 axis = poses[tip].linear().col(2);
    EXPECT_NEAR(axis.z(), -1.0, 1e-12);
    EXPECT_NEAR(poses[tip].translation().z(), 0.3 - g.finger_length, 1e-12);
  }
  EXPECT_TRUE(X_BT.linear().isUnitary(1e-12));
  EXPECT_NEAR(X_BT.linear().determinant(), 1.0, 1e-12);
}

TEST(GripperModel, LeftFingerIsOnTheNegativeClosingAxis) {
  const GripperGeometry g;
  EXPECT_LT(sensor_pose_in_tool(g, 3, 0.04).translation().x(), 0.0);
  EXPECT_GT(sensor_pose_in_tool(g, 11, 0.04).translation().x(), 0.0);
  EXPECT_EQ(finger_of(7), Finger::kLeft);
  EXPECT_EQ(finger_of(8), Finger::kRight);
}

}  // namespace
}  // namespace proxfusion::robot
