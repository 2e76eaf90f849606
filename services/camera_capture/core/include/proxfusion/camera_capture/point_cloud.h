#pragma once
// Depth + colour -> organized XYZRGB points (the maths of rt/<camera>/points, without DDS).
#include <cstdint>
#include <cstring>

#include "proxfusion/camera_capture/rgbd.h"

namespace proxfusion::camera_capture {

/// The float PCL stores in `rgb`: its bits are 0x00RRGGBB.
inline float pack_rgb(uint8_t r, uint8_t g, uint8_t b) {
  const uint32_t bits = (static_cast<uint32_t>(r) << 16) | (static_cast<uint32_t>(g) << 8) | b;
  float value;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

/// Back-projects every pixel of the registered depth image through the pinhole model into the
/// optical frame (z forward, x right, y down; metres) and writes width x height points of
/// kPointStep bytes, row-major, to `out` (which must hold that many bytes). Pixels with depth 0
/// (no return) become NaN x y z (their colour is kept). Distortion is not applied: the depth is
/// taken as rendered/registered on the ideal pinhole grid. Returns the number of valid points.
/// Preconditions: validate(images, intrinsics) is empty.
size_t depth_to_xyzrgb(const RgbdImage& images, const Intrinsics& intrinsics, uint8_t* out);

}  // namespace proxfusion::camera_capture
