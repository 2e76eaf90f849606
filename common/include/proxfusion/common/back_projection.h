#pragma once
// Registered depth + colour -> organized XYZRGB points: the maths shared by camera_capture (which
// publishes rt/<camera>/points) and perception (which builds its cloud from the plain frame).
// No OpenCV, no DDS: images are plain row-major buffers.
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace proxfusion {

/// Bytes of one point: FLOAT32 x y z at 0, 4, 8 (metres, optical frame: z forward, x right,
/// y down), then at 12 a float whose bits are 0x00RRGGBB, as PCL's PointXYZRGB is serialised.
constexpr size_t kXyzrgbPointBytes = 16;

/// The float PCL stores in `rgb`: its bits are 0x00RRGGBB.
inline float pack_rgb(uint8_t r, uint8_t g, uint8_t b) {
  const uint32_t bits = (static_cast<uint32_t>(r) << 16) | (static_cast<uint32_t>(g) << 8) | b;
  float value;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

/// A depth image and the colour image registered to it, both width x height.
struct DepthColorView {
  const uint16_t* depth = nullptr;  ///< depth units (PinholeModel::depth_scale), 0 = no return
  size_t depth_row_pixels = 0;      ///< distance between rows, in uint16 elements (>= width)
  const uint8_t* color = nullptr;   ///< R G B bytes
  size_t color_row_bytes = 0;       ///< distance between rows in bytes (>= 3 width)
  uint32_t width = 0;
  uint32_t height = 0;
};

/// Pinhole intrinsics of the colour camera (pixels; pixel centres at integer coordinates).
struct PinholeModel {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double depth_scale = 0.001;  ///< metres per depth unit
};

/// Back-projects every pixel (x = z (u - cx) / fx, y = z (v - cy) / fy) and writes width x
/// height points of kXyzrgbPointBytes, row-major, to `out`, which must hold that many bytes.
/// Pixels with depth 0 become NaN x y z and keep their colour (the cloud stays organized).
/// Distortion is not applied: the depth is taken as registered on the ideal pinhole grid.
/// Returns the number of points with depth. The caller checks sizes and intrinsics first.
size_t back_project_xyzrgb(const DepthColorView& images, const PinholeModel& camera, uint8_t* out);

}  // namespace proxfusion
