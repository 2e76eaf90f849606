#pragma once
// Checks of incoming sensor messages. Each returns an empty string when the message is usable,
// or the reason it is not; the caller drops the sample, counts it as "malformed/<topic>" and
// carries on.
#include <cstddef>
#include <string>

#include "proxfusion_idl_types.h"

namespace proxfusion::msgs {

/// Largest image or cloud payload a service accepts (bytes); a header claiming more is rejected
/// before anything is allocated from it.
constexpr size_t kMaxPayloadBytes = 256u * 1024u * 1024u;

/// data.size() == step * height, step >= width * bytes-per-pixel of the encoding, known encoding.
std::string validate_image(const sensor_msgs::msg::Image& image);
/// Bytes per pixel of an encoding ("rgb8" 3, "16UC1" 2, ...), 0 if unknown.
size_t bytes_per_pixel(const std::string& encoding);
/// k has positive focal lengths, width and height are non-zero.
std::string validate_camera_info(const sensor_msgs::msg::CameraInfo& info);
/// row_step == width * point_step, data.size() == row_step * height, every field inside the
/// point and of a known datatype, fields named in `required` present as FLOAT32.
std::string validate_point_cloud(const sensor_msgs::msg::PointCloud2& cloud, const char* const* required = nullptr);
/// Size in bytes of a PointField datatype (FLOAT32 4, ...), 0 if unknown.
size_t datatype_size(uint8_t datatype);
/// Offset of a named field, or -1.
int field_offset(const sensor_msgs::msg::PointCloud2& cloud, const std::string& name);

}  // namespace proxfusion::msgs
