// libFuzzer target: bytes from the finger board's serial line, split into lines and parsed as the
// link does (LineSplitter, parse_frame_line).
#include <cstdint>
#include <string_view>

#include "proxfusion/finger_sensing/serial_link.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace proxfusion::finger_sensing;
  LineSplitter splitter(256);
  size_t frames = 0;
  // In two halves, as reads from a tty arrive.
  const auto on_line = [&](std::string_view line, bool overlong, size_t) {
    if (overlong) return;
    const ParsedLine parsed = parse_frame_line(line);
    if (parsed.kind == LineKind::kFrame) ++frames;
  };
  const char* bytes = reinterpret_cast<const char*>(data);
  splitter.feed(bytes, size / 2, on_line);
  splitter.feed(bytes + size / 2, size - size / 2, on_line);
  (void)parse_frame_line(std::string_view(bytes, size));  // the whole input as one line too
  (void)splitter.discard_partial();
  return frames > size ? 1 : 0;
}
