#pragma once
// IDL <-> core conversions of finger_sensing, and the core settings from the Protobuf config.
// Every to_core function returns an empty string when the message is usable, or why it is not
// (the caller drops it and counts it as "malformed/<topic>").
#include <string>
#include <vector>

#include "finger_sensing.pb.h"
#include "proxfusion/finger_sensing/finger_processor.h"
#include "proxfusion/finger_sensing/pairing.h"
#include "proxfusion/finger_sensing/serial_link.h"
#include "proxfusion_idl_types.h"

namespace proxfusion::finger_sensing {

/// Colours of the proximity points (paper, Fig. 2): pink from the left finger, cyan from the right.
struct Rgb {
  uint8_t r, g, b;
};
inline constexpr Rgb kLeftFingerColour{255, 105, 180};
inline constexpr Rgb kRightFingerColour{0, 255, 255};

/// Stamp > 0 and every count <= 65535 (the board is 16-bit).
std::string to_raw_sample(const proxfusion_msgs::msg::FingerRawCounts& msg, RawSample* sample);
/// Stamp > 0 and a finite tool pose with a unit quaternion.
std::string to_arm_pose(const proxfusion_msgs::msg::ArmState& msg, StampNs* stamp, Isometry3* X_BaseTool);
/// Stamp > 0 and a finite width in [0, 1] m.
std::string to_gripper_width(const proxfusion_msgs::msg::GripperState& msg, StampNs* stamp, double* width);

/// FingerState of a reading (frame "base"); x is +inf for sensors with nothing in range.
void to_finger_state(const FingerReading& reading, proxfusion_msgs::msg::FingerState* state);

/// Point layout of the proximity clouds: x y z (FLOAT32), rgb (FLOAT32 holding 0x00RRGGBB, the
/// PCL/rviz convention), sensor (UINT8, 0-15), finger (UINT8, 0 left, 1 right); 20 bytes a point.
inline constexpr uint32_t kPointStep = 20;
sensor_msgs::msg::PointCloud2 to_point_cloud(const std::vector<ProximityPoint>& points, StampNs stamp,
                                             const std::string& frame_id = "base");

ContactSettings contact_settings(const pb::FingerContact& config);
PairingSettings pairing_settings(const pb::FingerPairing& config);
SerialSettings serial_settings(const pb::FingerSerialLink& config);

}  // namespace proxfusion::finger_sensing
