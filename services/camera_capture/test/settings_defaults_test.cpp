// The service runs with the schema's defaults (idl/proto/camera*.proto, copied field by field in
// main.cpp); the settings structs' own defaults must be the same, so that code that builds a
// struct directly (tests, tools, a caller of the core library) gets what the service would.
#include <gtest/gtest.h>

#include "camera.pb.h"
#include "camera_capture.pb.h"
#include "proxfusion/camera_capture/camera_capture_adapter.h"
#include "proxfusion/camera_capture/openni2_source.h"
#include "proxfusion/camera_capture/replay_source.h"
#include "proxfusion/camera_capture/rgbd.h"

namespace proxfusion::camera_capture {
namespace {

TEST(SettingsDefaults, IntrinsicsAreTheSchemas) {
  const pb::CameraIntrinsics schema;
  const Intrinsics code;
  EXPECT_EQ(code.width, schema.width());
  EXPECT_EQ(code.height, schema.height());
  EXPECT_EQ(code.fx, schema.fx());
  EXPECT_EQ(code.fy, schema.fy());
  EXPECT_EQ(code.cx, schema.cx());
  EXPECT_EQ(code.cy, schema.cy());
  EXPECT_EQ(code.depth_scale, schema.depth_scale());
  EXPECT_EQ(code.distortion_model, schema.distortion_model());
  EXPECT_EQ(code.d.size(), static_cast<size_t>(schema.d_size()));
}

TEST(SettingsDefaults, ReplayOpenNI2AndCaptureSettingsAreTheSchemas) {
  const pb::ReplaySourceSettings replay_schema;
  const ReplaySettings replay;
  EXPECT_EQ(replay.path, replay_schema.path());
  EXPECT_EQ(replay.rate_hz, replay_schema.rate_hz());
  EXPECT_EQ(replay.loop, replay_schema.loop());

  const pb::OpenNI2SourceSettings device_schema;
  const OpenNI2Settings device;
  EXPECT_EQ(device.device_uri, device_schema.device_uri());
  EXPECT_EQ(device.width, device_schema.width());
  EXPECT_EQ(device.height, device_schema.height());
  EXPECT_EQ(device.fps, device_schema.fps());
  EXPECT_EQ(device.register_depth_to_color, device_schema.register_depth_to_color());
  EXPECT_EQ(device.max_pair_skew_s, device_schema.max_pair_skew_s());

  const pb::CameraCaptureConfig config;
  const CaptureSettings capture;
  EXPECT_EQ(capture.camera_id, config.camera_id());
  EXPECT_EQ(capture.frame_id, config.frame_id());
  EXPECT_EQ(capture.publish_points, config.publish_points());
}

}  // namespace
}  // namespace proxfusion::camera_capture
