#pragma once
// QoS profile names. The QoS itself lives in the Fast DDS XML profiles (deploy/dds/profiles.xml);
// code only picks a profile by name, so deployments can change depth, reliability and transports
// without a rebuild. Every profile exists as a data_writer and a data_reader profile.
namespace proxfusion::qos {

/// Small sensor samples at 100 Hz (finger counts, finger state): best effort, keep last 50.
inline constexpr const char* kSensor = "sensor";
/// Large sensor samples (images, point clouds): best effort, keep last 2.
inline constexpr const char* kSensorLarge = "sensor_large";
/// Plain camera frames (PlainRgbdFrame) on one host: best effort, keep last 2, data-sharing with
/// readers on the host (the writer's pool in shared memory), the transports for the others.
inline constexpr const char* kFrames = "frames";
/// State streams whose every sample matters (arm and gripper state): reliable, keep last 200.
inline constexpr const char* kState = "state";
/// Commands, goals, results, feedback and requests: reliable, keep last 100.
inline constexpr const char* kCommand = "command";
/// Last-value topics for late joiners (extrinsics, calibration, diagnostics, ground truth,
/// experiment progress): reliable, TRANSIENT_LOCAL, keep last 1 per instance.
inline constexpr const char* kLatched = "latched";
/// Large last-value samples (the accumulated proximity scan): reliable, TRANSIENT_LOCAL, keep last 1.
inline constexpr const char* kLatchedLarge = "latched_large";

}  // namespace proxfusion::qos
