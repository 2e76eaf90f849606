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

static_assert(kPointStep == kXyzrgbPointBytes, "one point layout for every cloud");

size_t depth_to_xyzrgb(const RgbdImage& images, const Intrinsics& intrinsics, uint8_t* out) {
  DepthColorView view;
  view.depth = images.depth.ptr<uint16_t>(0);
  view.depth_row_pixels = images.depth.step1();
  view.color = images.color.ptr<uint8_t>(0);
  view.color_row_bytes = images.color.step;
  view.width = static_cast<uint32_t>(images.depth.cols);
  view.height = static_cast<uint32_t>(images.depth.rows);
  return back_project_xyzrgb(
      view, PinholeModel{intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy, intrinsics.depth_scale}, out);
}

}  // namespace proxfusion::camera_capture
