#include <cmath>
#include <limits>

#include "proxfusion/camera_capture/point_cloud.h"
#include "proxfusion/camera_capture/rgbd.h"

namespace proxfusion::camera_capture {

std::string validate(const Intrinsics& intrinsics) {
  const Intrinsics& k = intrinsics;
  if (k.width == 0 || k.height == 0) return "zero image size";
  for (double v : {k.fx, k.fy, k.cx, k.cy, k.depth_scale}) {
    if (!std::isfinite(v)) return "non-finite intrinsics";
  }
  if (!(k.fx > 0.0) || !(k.fy > 0.0)) return "focal lengths must be positive";
  if (!(k.depth_scale > 0.0)) return "depth scale must be positive";
  return {};
}

std::string validate(const RgbdImage& images, const Intrinsics& intrinsics) {
  const Intrinsics& k = intrinsics;
  if (images.color.type() != CV_8UC3) return "colour is not 8-bit 3-channel";
  if (images.depth.type() != CV_16UC1) return "depth is not 16-bit single-channel";
  const auto w = static_cast<int>(k.width), h = static_cast<int>(k.height);
  if (images.color.cols != w || images.color.rows != h) {
    return "colour is " + std::to_string(images.color.cols) + "x" + std::to_string(images.color.rows) +
           ", intrinsics say " + std::to_string(w) + "x" + std::to_string(h);
  }
  if (images.depth.cols != w || images.depth.rows != h) {
    return "depth is " + std::to_string(images.depth.cols) + "x" + std::to_string(images.depth.rows) +
           ", intrinsics say " + std::to_string(w) + "x" + std::to_string(h);
  }
  return {};
}

size_t depth_to_xyzrgb(const RgbdImage& images, const Intrinsics& intrinsics, uint8_t* out) {
  const Intrinsics& k = intrinsics;
  const int w = images.depth.cols, h = images.depth.rows;
  // Per-column and per-row factors of the back-projection: x = z (u - cx) / fx, y = z (v - cy) / fy.
  std::vector<float> column_factor(static_cast<size_t>(w));
  for (int u = 0; u < w; ++u) column_factor[static_cast<size_t>(u)] = static_cast<float>((u - k.cx) / k.fx);
  const float scale = static_cast<float>(k.depth_scale);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  size_t valid = 0;
  for (int v = 0; v < h; ++v) {
    const float row_factor = static_cast<float>((v - k.cy) / k.fy);
    const uint16_t* depth = images.depth.ptr<uint16_t>(v);
    const uint8_t* rgb = images.color.ptr<uint8_t>(v);
    uint8_t* row = out + static_cast<size_t>(v) * static_cast<size_t>(w) * kPointStep;
    for (int u = 0; u < w; ++u, rgb += 3) {
      float point[4];
      const uint16_t d = depth[u];
      if (d == 0) {
        point[0] = point[1] = point[2] = nan;
      } else {
        const float z = static_cast<float>(d) * scale;
        point[0] = z * column_factor[static_cast<size_t>(u)];
        point[1] = z * row_factor;
        point[2] = z;
        ++valid;
      }
      point[3] = pack_rgb(rgb[0], rgb[1], rgb[2]);
      std::memcpy(row + static_cast<size_t>(u) * kPointStep, point, kPointStep);  // no aliasing of the byte buffer
    }
  }
  return valid;
}

}  // namespace proxfusion::camera_capture
