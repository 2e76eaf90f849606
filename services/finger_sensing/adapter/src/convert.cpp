#include "proxfusion/finger_sensing/convert.h"

#include <cmath>
#include <cstring>

#include "proxfusion/msgs/convert.h"

namespace proxfusion::finger_sensing {

std::string to_raw_sample(const proxfusion_msgs::msg::FingerRawCounts& msg, RawSample* sample) {
  const StampNs stamp = msgs::to_stamp(msg.header().stamp());
  if (stamp <= 0) return "no stamp";
  for (int i = 0; i < kSensors; ++i) {
    if (msg.counts()[i] > kMaxCount)
      return "count " + std::to_string(i) + " above 65535: " + std::to_string(msg.counts()[i]);
  }
  sample->stamp = stamp;
  sample->sequence = msg.sequence_number();
  for (int i = 0; i < kSensors; ++i) sample->counts[i] = msg.counts()[i];
  return {};
}

std::string to_arm_pose(const proxfusion_msgs::msg::ArmState& msg, StampNs* stamp, Isometry3* X_BaseTool) {
  *stamp = msgs::to_stamp(msg.header().stamp());
  if (*stamp <= 0) return "no stamp";
  if (!msgs::is_valid(msg.tool_pose())) return "tool_pose is not a finite pose with a unit quaternion";
  *X_BaseTool = msgs::to_eigen(msg.tool_pose());
  return {};
}

std::string to_gripper_width(const proxfusion_msgs::msg::GripperState& msg, StampNs* stamp, double* width) {
  *stamp = msgs::to_stamp(msg.header().stamp());
  if (*stamp <= 0) return "no stamp";
  if (!std::isfinite(msg.width()) || msg.width() < 0.0 || msg.width() > 1.0) {
    return "width " + std::to_string(msg.width()) + " m is not in [0, 1]";
  }
  *width = msg.width();
  return {};
}

void to_finger_state(const FingerReading& reading, proxfusion_msgs::msg::FingerState* state) {
  state->header(msgs::make_header(reading.stamp, "base"));
  state->sequence_number(reading.sequence);
  state->arm_stamp(msgs::to_time(reading.arm_stamp));
  for (int i = 0; i < kSensors; ++i) {
    state->x()[i] = reading.distance_m[i];
    state->valid()[i] = reading.valid[i];
    state->sai()[i] = reading.contact[i];
    state->s()[i] = msgs::to_pose(reading.X_BaseSensor[i]);
    state->raw()[i] = reading.raw[i];
  }
  state->gripper_width(reading.gripper_width);
}

sensor_msgs::msg::PointCloud2 to_point_cloud(const std::vector<ProximityPoint>& points, StampNs stamp,
                                             const std::string& frame_id) {
  sensor_msgs::msg::PointCloud2 cloud;
  cloud.header(msgs::make_header(stamp, frame_id));
  struct FieldSpec {
    const char* name;
    uint32_t offset;
    uint8_t datatype;
  };
  using sensor_msgs::msg::PointField_Constants::FLOAT32;
  using sensor_msgs::msg::PointField_Constants::UINT8;
  const FieldSpec specs[] = {{"x", 0, FLOAT32},    {"y", 4, FLOAT32},     {"z", 8, FLOAT32},
                             {"rgb", 12, FLOAT32}, {"sensor", 16, UINT8}, {"finger", 17, UINT8}};
  for (const FieldSpec& spec : specs) {
    sensor_msgs::msg::PointField field;
    field.name(spec.name);
    field.offset(spec.offset);
    field.datatype(spec.datatype);
    field.count(1);
    cloud.fields().push_back(field);
  }
  cloud.height(1);
  cloud.width(static_cast<uint32_t>(points.size()));
  cloud.is_bigendian(false);
  cloud.point_step(kPointStep);
  cloud.row_step(kPointStep * cloud.width());
  cloud.is_dense(true);
  std::vector<uint8_t>& data = cloud.data();
  data.assign(static_cast<size_t>(cloud.row_step()), 0);
  uint8_t* out = data.data();
  for (const ProximityPoint& point : points) {
    const float xyz[3] = {static_cast<float>(point.p_Base.x()), static_cast<float>(point.p_Base.y()),
                          static_cast<float>(point.p_Base.z())};
    const bool left = robot::finger_of(point.sensor) == robot::Finger::kLeft;
    const Rgb colour = left ? kLeftFingerColour : kRightFingerColour;
    const uint32_t packed = (uint32_t{colour.r} << 16) | (uint32_t{colour.g} << 8) | uint32_t{colour.b};
    std::memcpy(out, xyz, sizeof(xyz));
    std::memcpy(out + 12, &packed, sizeof(packed));
    out[16] = static_cast<uint8_t>(point.sensor);
    out[17] = left ? 0 : 1;
    out += kPointStep;
  }
  return cloud;
}

ContactSettings contact_settings(const pb::FingerContact& config) {
  ContactSettings s;
  s.min_approach_span_m = config.min_approach_span_m();
  s.post_contact_span_m = config.post_contact_span_m();
  s.window_span_m = config.window_span_m();
  s.window_knots = config.window_knots();
  s.merge_distance_m = config.merge_distance_m();
  s.slope_drop_ratio = config.slope_drop_ratio();
  s.min_slope_fraction = config.min_slope_fraction();
  s.max_slope_fraction = config.max_slope_fraction();
  s.min_significance = config.min_significance();
  s.release_margin_m = config.release_margin_m();
  s.release_samples = config.release_samples();
  s.retreat_reset_m = config.retreat_reset_m();
  s.lateral_reset_m = config.lateral_reset_m();
  s.refine_span_m = config.refine_span_m();
  s.min_sample_snr = config.min_sample_snr();
  s.min_knee_snr = config.min_knee_snr();
  s.noise_sigma_counts = config.noise_sigma_counts();
  s.noise_relative = config.noise_relative();
  return s;
}

PairingSettings pairing_settings(const pb::FingerPairing& config) {
  PairingSettings s;
  s.max_state_gap_ns = from_seconds(config.max_state_gap_s());
  s.max_wait_ns = from_seconds(config.max_wait_s());
  s.max_pending = config.max_pending();
  s.history_ns = from_seconds(config.history_s());
  return s;
}

SerialSettings serial_settings(const pb::FingerSerialLink& config) {
  SerialSettings s;
  s.device = config.device();
  s.baud = config.baud();
  s.reconnect_period_s = config.reconnect_period_s();
  s.silence_timeout_s = config.silence_timeout_s();
  s.max_line_length = config.max_line_length();
  s.compensate_transmission_time = config.compensate_transmission_time();
  return s;
}

}  // namespace proxfusion::finger_sensing
