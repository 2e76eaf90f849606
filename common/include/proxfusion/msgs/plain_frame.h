#pragma once
// The plain camera frame (proxfusion_msgs::msg::PlainRgbdFrame, rt/<camera>/frame): limits,
// the check a reader makes before using one, and its fixed-size text fields.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "proxfusion/common/time.h"
#include "proxfusion_idl_types.h"

namespace proxfusion::msgs {

/// The largest frame the type holds (its arrays are sized for it).
constexpr uint32_t kPlainFrameMaxWidth = 640;
constexpr uint32_t kPlainFrameMaxHeight = 480;

/// Empty when the frame is usable, else why not: width or height 0 or beyond the arrays,
/// focal lengths not finite and positive, principal point or depth scale not finite (scale
/// not positive), a text field without its terminating NUL, an unknown extrinsics source, or
/// extrinsics that are not finite with a unit quaternion.
std::string validate_plain_frame(const proxfusion_msgs::msg::PlainRgbdFrame& frame);

/// The frame's stamp (stamp_sec, stamp_nanosec) in ns, and back.
inline StampNs stamp_of(const proxfusion_msgs::msg::PlainRgbdFrame& frame) {
  return static_cast<StampNs>(frame.stamp_sec()) * 1000000000 + static_cast<StampNs>(frame.stamp_nanosec());
}
inline void set_stamp(proxfusion_msgs::msg::PlainRgbdFrame& frame, StampNs stamp) {
  frame.stamp_sec(static_cast<int32_t>(stamp / 1000000000));
  frame.stamp_nanosec(static_cast<uint32_t>(stamp % 1000000000));
}

/// The text of a NUL-terminated fixed-size field (up to the first NUL; all of it when none).
template <size_t N>
std::string text_of(const std::array<char, N>& field) {
  size_t length = 0;
  while (length < N && field[length] != '\0') ++length;
  return std::string(field.data(), length);
}

/// Writes `text` and its NUL (the rest zeroed). False, and the field left empty, when it does not
/// fit (N - 1 characters at most).
template <size_t N>
bool set_text(std::array<char, N>& field, const std::string& text) {
  field.fill('\0');
  if (text.size() >= N) return false;
  for (size_t i = 0; i < text.size(); ++i) field[i] = text[i];
  return true;
}

}  // namespace proxfusion::msgs
