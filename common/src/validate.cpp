#include "proxfusion/msgs/validate.h"

#include <cmath>
#include <cstdlib>

#include "proxfusion/msgs/plain_frame.h"

namespace proxfusion::msgs {

size_t bytes_per_pixel(const std::string& encoding) {
  if (encoding == "rgb8" || encoding == "bgr8" || encoding == "8UC3") return 3;
  if (encoding == "rgba8" || encoding == "bgra8" || encoding == "8UC4") return 4;
  if (encoding == "mono8" || encoding == "8UC1") return 1;
  if (encoding == "16UC1" || encoding == "mono16") return 2;
  if (encoding == "32FC1") return 4;
  return 0;
}

std::string validate_image(const sensor_msgs::msg::Image& image) {
  const size_t bpp = bytes_per_pixel(image.encoding());
  if (bpp == 0) return "unknown encoding '" + image.encoding() + "'";
  if (image.width() == 0 || image.height() == 0) return "empty image";
  if (static_cast<uint64_t>(image.step()) < static_cast<uint64_t>(image.width()) * bpp) {
    return "step " + std::to_string(image.step()) + " is shorter than width * " + std::to_string(bpp);
  }
  const uint64_t expected = static_cast<uint64_t>(image.step()) * image.height();
  if (expected > kMaxPayloadBytes) return "claims " + std::to_string(expected) + " bytes";
  if (image.data().size() != expected) {
    return "data has " + std::to_string(image.data().size()) + " bytes, step * height is " + std::to_string(expected);
  }
  if (image.is_bigendian() && bpp > 1 && image.encoding() != "rgb8" && image.encoding() != "bgr8") {
    return "big-endian multi-byte pixels are not supported";
  }
  return {};
}

std::string validate_camera_info(const sensor_msgs::msg::CameraInfo& info) {
  if (info.width() == 0 || info.height() == 0) return "zero image size";
  const auto& k = info.k();
  for (double v : k) {
    if (!std::isfinite(v)) return "non-finite intrinsics";
  }
  if (!(k[0] > 0.0) || !(k[4] > 0.0)) return "focal lengths must be positive";
  return {};
}

size_t datatype_size(uint8_t datatype) {
  switch (datatype) {
    case 1:
    case 2:
      return 1;  // INT8, UINT8
    case 3:
    case 4:
      return 2;  // INT16, UINT16
    case 5:
    case 6:
    case 7:
      return 4;  // INT32, UINT32, FLOAT32
    case 8:
      return 8;  // FLOAT64
    default:
      return 0;
  }
}

int field_offset(const sensor_msgs::msg::PointCloud2& cloud, const std::string& name) {
  for (const auto& field : cloud.fields()) {
    if (field.name() == name) return static_cast<int>(field.offset());
  }
  return -1;
}

std::string validate_point_cloud(const sensor_msgs::msg::PointCloud2& cloud, const char* const* required) {
  if (cloud.point_step() == 0) return "point_step is 0";
  const uint64_t row = static_cast<uint64_t>(cloud.width()) * cloud.point_step();
  if (cloud.row_step() != row) {
    return "row_step " + std::to_string(cloud.row_step()) + " != width * point_step " + std::to_string(row);
  }
  const uint64_t expected = row * cloud.height();
  if (expected > kMaxPayloadBytes) return "header claims " + std::to_string(expected) + " bytes";
  if (cloud.data().size() != expected) {
    return "data has " + std::to_string(cloud.data().size()) + " bytes, row_step * height is " +
           std::to_string(expected);
  }
  if (cloud.is_bigendian()) return "big-endian clouds are not supported";
  for (const auto& field : cloud.fields()) {
    const size_t size = datatype_size(field.datatype());
    if (size == 0) return "field '" + field.name() + "' has unknown datatype " + std::to_string(field.datatype());
    if (static_cast<uint64_t>(field.offset()) + size * std::max<uint32_t>(field.count(), 1) > cloud.point_step()) {
      return "field '" + field.name() + "' lies outside point_step";
    }
  }
  if (required) {
    for (const char* const* name = required; *name; ++name) {
      bool found = false;
      for (const auto& field : cloud.fields()) {
        if (field.name() == *name) {
          if (field.datatype() != 7) return std::string("field '") + *name + "' must be FLOAT32";
          found = true;
        }
      }
      if (!found) return std::string("missing field '") + *name + "'";
    }
  }
  return {};
}

}  // namespace proxfusion::msgs

// ---------------------------------------------------------------------------- plain frame
namespace proxfusion::msgs {

namespace {

bool finite(float value) { return std::isfinite(value); }

template <size_t N>
bool terminated(const std::array<char, N>& field) {
  for (char c : field) {
    if (c == '\0') return true;
  }
  return false;
}

}  // namespace

std::string validate_plain_frame(const proxfusion_msgs::msg::PlainRgbdFrame& frame) {
  if (frame.width() == 0 || frame.height() == 0) return "empty frame (width or height 0)";
  if (frame.width() > kPlainFrameMaxWidth || frame.height() > kPlainFrameMaxHeight) {
    return "frame of " + std::to_string(frame.width()) + "x" + std::to_string(frame.height()) +
           " is larger than the type holds (640x480)";
  }
  if (!finite(frame.fx()) || !finite(frame.fy()) || frame.fx() <= 0 || frame.fy() <= 0) {
    return "focal lengths must be finite and positive";
  }
  if (!finite(frame.cx()) || !finite(frame.cy())) return "principal point is not finite";
  if (!finite(frame.depth_scale_m()) || frame.depth_scale_m() <= 0) return "depth scale must be finite and positive";
  if (!terminated(frame.frame_id()) || !terminated(frame.extrinsics_parent_frame())) {
    return "a text field has no terminating NUL";
  }
  if (frame.extrinsics_source() > proxfusion_msgs::msg::DetectedObjectArray_Constants::EXTRINSICS_CORRECTED) {
    return "unknown extrinsics source " + std::to_string(frame.extrinsics_source());
  }
  if (frame.extrinsics_source() != proxfusion_msgs::msg::DetectedObjectArray_Constants::EXTRINSICS_NONE) {
    double norm2 = 0;
    for (float v : frame.extrinsics_translation_m()) {
      if (!finite(v)) return "extrinsics translation is not finite";
    }
    for (float v : frame.extrinsics_rotation_xyzw()) {
      if (!finite(v)) return "extrinsics rotation is not finite";
      norm2 += static_cast<double>(v) * v;
    }
    if (std::abs(norm2 - 1.0) > 1e-3) return "extrinsics rotation is not a unit quaternion";
  }
  return {};
}

}  // namespace proxfusion::msgs
