#pragma once
// The hand as every service sees it: the parallel gripper, its 16 proximity/contact sensors and
// their poses. Shared by the simulator (to place the simulated sensors) and by finger_sensing and
// exploration (to turn readings into points), so both sides use one model.
#include <array>

#include "proxfusion/common/geometry.h"

namespace proxfusion::pb {
class GripperGeometry;
}

namespace proxfusion::robot {

constexpr int kSensorCount = 16;
constexpr int kLeftTip = 7;
constexpr int kRightTip = 15;

enum class Finger { kLeft = 0, kRight = 1 };

inline Finger finger_of(int sensor) { return sensor < 8 ? Finger::kLeft : Finger::kRight; }
inline bool is_tip(int sensor) { return sensor == kLeftTip || sensor == kRightTip; }
/// Position along the inner row, 0 nearest the palm (tips: 7).
inline int row_index(int sensor) { return sensor % 8; }

struct GripperGeometry {
  double finger_length = 0.100;        ///< palm to fingertip along +z_tool (m)
  double first_sensor_offset = 0.022;  ///< palm to sensors 0 and 8 (m)
  double sensor_spacing = 0.011;       ///< between inner sensors (m)
  double finger_thickness = 0.012;     ///< pad surface to outer face (m)
  double finger_width = 0.020;         ///< along +y_tool (m)
  double min_width = 0.0;              ///< pad-to-pad opening range (m)
  double max_width = 0.170;
  Isometry3 X_WristTool = Isometry3::Identity();
};

GripperGeometry from_proto(const pb::GripperGeometry& config);

/// X_ToolSensor: pose of sensor `sensor` in the tool frame when the pads are `width` apart.
Isometry3 sensor_pose_in_tool(const GripperGeometry& geometry, int sensor, double width);

/// All 16 sensor poses in the base frame, for the tool at X_BaseTool.
std::array<Isometry3, kSensorCount> sensor_poses(const GripperGeometry& geometry, const Isometry3& X_BaseTool,
                                                 double width);

/// The point a sensor measures: `distance` along its +z from its pose.
inline Vector3 measured_point(const Isometry3& X_BaseSensor, double distance) {
  return X_BaseSensor * Vector3(0.0, 0.0, distance);
}

/// Tool pose with the fingers pointing straight down (-z of base) and the closing axis turned
/// `yaw` rad about base +z from base +x.
Isometry3 tool_pose_pointing_down(const Vector3& p_BaseTool, double yaw);

}  // namespace proxfusion::robot
