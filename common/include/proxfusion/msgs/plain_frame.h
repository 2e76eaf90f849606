#pragma once
// The plain camera frame (proxfusion_msgs::msg::PlainRgbdFrame, rt/<camera>/frame): limits,
// the check a reader makes before using one, and its fixed-size text fields.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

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
