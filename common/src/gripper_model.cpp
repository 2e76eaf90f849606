#include "proxfusion/robot/gripper_model.h"

#include "proxfusion/common/proto_geometry.h"
#include "robot.pb.h"

namespace proxfusion::robot {

GripperGeometry from_proto(const pb::GripperGeometry& config) {
  GripperGeometry g;
  g.finger_length = config.finger_length();
  g.first_sensor_offset = config.first_sensor_offset();
  g.sensor_spacing = config.sensor_spacing();
  g.finger_thickness = config.finger_thickness();
  g.finger_width = config.finger_width();
  g.min_width = config.min_width();
  g.max_width = config.max_width();
  g.X_WristTool = to_eigen(config.wrist_to_tool());
  return g;
}

Isometry3 sensor_pose_in_tool(const GripperGeometry& g, int sensor, double width) {
  const double half = 0.5 * width;
  Isometry3 X_TS = Isometry3::Identity();
  Eigen::Matrix3d R;
  if (is_tip(sensor)) {
    // Looks down the fingers (+z_tool), from the middle of the fingertip.
    const double x = (sensor == kLeftTip ? -1.0 : 1.0) * (half + 0.5 * g.finger_thickness);
    X_TS.translation() = Vector3(x, 0.0, g.finger_length);
    R.col(0) = Vector3::UnitX();
    R.col(2) = Vector3::UnitZ();
  } else {
    const double z = g.first_sensor_offset + g.sensor_spacing * row_index(sensor);
    if (finger_of(sensor) == Finger::kLeft) {
      X_TS.translation() = Vector3(-half, 0.0, z);
      R.col(2) = Vector3::UnitX();  // looks across at the right finger
    } else {
      X_TS.translation() = Vector3(half, 0.0, z);
      R.col(2) = -Vector3::UnitX();
    }
    R.col(0) = Vector3::UnitZ();
  }
  R.col(1) = R.col(2).cross(R.col(0));
  X_TS.linear() = R;
  return X_TS;
}

std::array<Isometry3, kSensorCount> sensor_poses(const GripperGeometry& geometry, const Isometry3& X_BaseTool,
                                                 double width) {
  std::array<Isometry3, kSensorCount> poses;
  for (int i = 0; i < kSensorCount; ++i) poses[i] = X_BaseTool * sensor_pose_in_tool(geometry, i, width);
  return poses;
}

Isometry3 tool_pose_pointing_down(const Vector3& p_BaseTool, double yaw) {
  Isometry3 X = Isometry3::Identity();
  const Vector3 x(std::cos(yaw), std::sin(yaw), 0.0);
  const Vector3 z(0.0, 0.0, -1.0);
  X.linear().col(0) = x;
  X.linear().col(1) = z.cross(x);
  X.linear().col(2) = z;
  X.translation() = p_BaseTool;
  return X;
}

}  // namespace proxfusion::robot
