#pragma once
// The frames camera_capture handles, as plain types (OpenCV images, no DDS): what a source
// delivers and what the adapter publishes.
#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "proxfusion/common/time.h"

namespace proxfusion::camera_capture {

/// Pinhole intrinsics of the colour camera; the depth image is registered to it (same size, same
/// intrinsics), as the simulator renders it and OpenNI2's depth-to-colour registration delivers it.
struct Intrinsics {
  uint32_t width = 640;          ///< px
  uint32_t height = 480;         ///< px
  double fx = 570.3;             ///< px
  double fy = 570.3;             ///< px
  double cx = 319.5;             ///< px, pixel centres at integer coordinates (ROS / OpenCV convention)
  double cy = 239.5;             ///< px
  double depth_scale = 0.001;    ///< metres per unit of the 16-bit depth image
  std::string distortion_model;  ///< "plumb_bob" (d = k1 k2 t1 t2 k3) or "" for none
  std::vector<double> d;
};

/// Empty when usable, else why not (zero size, non-positive or non-finite focal length, ...).
std::string validate(const Intrinsics& intrinsics);

/// Colour and registered depth taken together.
struct RgbdImage {
  cv::Mat color;  ///< CV_8UC3, R G B byte order
  cv::Mat depth;  ///< CV_16UC1, units of Intrinsics::depth_scale, 0 = no return
};

/// Byte layout of one point of the organized XYZRGB cloud, as PCL's PointXYZRGB is serialised:
/// FLOAT32 x y z at 0, 4, 8 (metres, optical frame), then `rgb` at 12: a float whose bits are
/// 0x00RRGGBB. 16 bytes per point.
constexpr uint32_t kPointStep = 16;
constexpr uint32_t kOffsetX = 0;
constexpr uint32_t kOffsetY = 4;
constexpr uint32_t kOffsetZ = 8;
constexpr uint32_t kOffsetRgb = 12;

/// Points in that layout, row-major; height 1 for an unorganized cloud.
struct PackedCloud {
  uint32_t width = 0;
  uint32_t height = 0;
  bool is_dense = false;  ///< true when no point is NaN
  std::vector<uint8_t> data;
};

/// One frame of a source: either RGB-D images (the usual case) or, for a replayed PCD file, only
/// points.
struct SourceFrame {
  StampNs stamp = 0;  ///< exposure time in the source's clock (ns)
  uint32_t sequence = 0;
  Intrinsics intrinsics;  ///< meaningful when has_images()
  RgbdImage images;
  PackedCloud points;  ///< filled only for points-only frames
  std::string origin;  ///< where it came from (file name, device), for logs

  bool has_images() const { return !images.color.empty(); }
};

/// Empty when the images fit the intrinsics (both images width x height, colour CV_8UC3, depth
/// CV_16UC1), else why not.
std::string validate(const RgbdImage& images, const Intrinsics& intrinsics);

}  // namespace proxfusion::camera_capture
