#pragma once
// FrameSource for a real Asus Xtion / PrimeSense through OpenNI2: colour (RGB888) and depth in
// millimetres, hardware-registered to the colour camera, paired by device timestamp and stamped
// with the host clock at pairing. Built when the OpenNI2 development files are found
// (PROXFUSION_HAVE_OPENNI2); otherwise make_openni2_source throws.
#include <memory>
#include <optional>
#include <string>

#include "proxfusion/camera_capture/frame_source.h"

namespace proxfusion::camera_capture {

struct OpenNI2Settings {
  std::string device_uri;  ///< empty: the first device found
  uint32_t width = 640;
  uint32_t height = 480;
  uint32_t fps = 30;
  bool register_depth_to_color = true;
  double max_pair_skew_s = 0.02;
  /// Calibrated colour intrinsics; absent: a pinhole from the device's reported field of view.
  std::optional<Intrinsics> intrinsics;
};

/// Whether this build has the OpenNI2 source.
bool openni2_available();

/// Opens the device and configures its streams. Throws std::runtime_error with a clear message
/// when OpenNI2 is not built in, when no device is connected (or `device_uri` is not found), or
/// when the device does not offer the requested modes.
std::unique_ptr<FrameSource> make_openni2_source(const OpenNI2Settings& settings);

}  // namespace proxfusion::camera_capture
