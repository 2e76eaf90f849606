#include "proxfusion/common/back_projection.h"

#include <limits>
#include <vector>

namespace proxfusion {

size_t back_project_xyzrgb(const DepthColorView& images, const PinholeModel& camera, uint8_t* out) {
  const uint32_t w = images.width, h = images.height;
  // Per-column and per-row factors of the back-projection.
  std::vector<float> column_factor(w);
  for (uint32_t u = 0; u < w; ++u) column_factor[u] = static_cast<float>((u - camera.cx) / camera.fx);
  const float scale = static_cast<float>(camera.depth_scale);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  size_t valid = 0;
  for (uint32_t v = 0; v < h; ++v) {
    const float row_factor = static_cast<float>((v - camera.cy) / camera.fy);
    const uint16_t* depth = images.depth + static_cast<size_t>(v) * images.depth_row_pixels;
    const uint8_t* rgb = images.color + static_cast<size_t>(v) * images.color_row_bytes;
    uint8_t* row = out + static_cast<size_t>(v) * w * kXyzrgbPointBytes;
    for (uint32_t u = 0; u < w; ++u, rgb += 3) {
      float point[4];
      const uint16_t d = depth[u];
      if (d == 0) {
        point[0] = point[1] = point[2] = nan;
      } else {
        const float z = static_cast<float>(d) * scale;
        point[0] = z * column_factor[u];
        point[1] = z * row_factor;
        point[2] = z;
        ++valid;
      }
      point[3] = pack_rgb(rgb[0], rgb[1], rgb[2]);
      std::memcpy(row + static_cast<size_t>(u) * kXyzrgbPointBytes, point, kXyzrgbPointBytes);
    }
  }
  return valid;
}

}  // namespace proxfusion
