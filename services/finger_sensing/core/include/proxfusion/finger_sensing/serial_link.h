#pragma once
// The sensor board on a serial tty. One frame a line, in ASCII (exact format in the service's
// README.md):
//
//   <sequence> <count0> <count1> ... <count15> [CR] LF
//
// decimal integers separated by one or more spaces, tabs or commas; sequence 0..4294967295 (the
// board's frame counter, wrapping), counts 0..65535. Lines starting with '#' are the board's
// comments (a banner at boot) and empty lines are ignored. Everything else that does not parse
// is counted and dropped; the link never stops for bad input.
//
// A reader thread opens the device (raw 8N1 at the configured baud), discards what was buffered
// before it opened, and reads lines. Each frame is stamped on arrival with the host clock (less
// the line's time on the wire, by default), then posted to the executor. When the device errors,
// hangs up or goes silent for silence_timeout, the link closes it and reopens it every
// reconnect_period until it is back. Counters (on the Diagnostics given):
//   serial/bytes, serial/frames, serial/connects, serial/disconnects, serial/open_failures,
//   serial/silent_reconnects, serial/malformed_lines, serial/short_frames, serial/long_frames,
//   serial/overlong_lines, serial/truncated_lines, serial/comment_lines, serial/sequence_gaps,
//   serial/lost_frames, serial/duplicate_frames, serial/sequence_restarts
#include <atomic>
#include <memory>
#include <string>
#include <string_view>
#include <thread>

#include "proxfusion/common/diagnostics.h"
#include "proxfusion/common/executor.h"
#include "proxfusion/finger_sensing/link.h"

namespace proxfusion::finger_sensing {

struct SerialSettings {
  std::string device;
  uint32_t baud = 115200;
  double reconnect_period_s = 0.5;
  double silence_timeout_s = 2.0;  ///< 0: never reopen a silent device
  size_t max_line_length = 256;
  bool compensate_transmission_time = true;
};

/// True for the termios rates 1200 ... 4000000 that the link can set.
bool is_supported_baud(uint32_t baud);

enum class LineKind { kFrame, kEmpty, kComment, kShortFrame, kLongFrame, kMalformed };

struct ParsedLine {
  LineKind kind = LineKind::kMalformed;
  uint32_t sequence = 0;
  Counts counts{};
  std::string problem;  ///< why it is not a frame
};

/// Parses one line (without its LF; a trailing CR is allowed).
ParsedLine parse_frame_line(std::string_view line);

/// Splits a byte stream into lines of at most max_length bytes. A longer line is reported once,
/// as overlong, when its LF arrives; its bytes are not kept.
class LineSplitter {
 public:
  explicit LineSplitter(size_t max_length) : max_length_(max_length) {}
  /// Calls on_line(std::string_view line, bool overlong, size_t wire_bytes) for every completed line.
  template <class OnLine>
  void feed(const char* data, size_t size, OnLine&& on_line) {
    for (size_t i = 0; i < size; ++i) {
      const char ch = data[i];
      ++wire_bytes_;
      if (ch == '\n') {
        on_line(std::string_view(line_), overlong_, wire_bytes_);
        line_.clear();
        overlong_ = false;
        wire_bytes_ = 0;
      } else if (!overlong_) {
        if (line_.size() >= max_length_) {
          overlong_ = true;
          line_.clear();
        } else {
          line_.push_back(ch);
        }
      }
    }
  }
  /// Drops a partial line (the device went away mid-line); true when there was one.
  bool discard_partial() {
    const bool had = wire_bytes_ > 0;
    line_.clear();
    overlong_ = false;
    wire_bytes_ = 0;
    return had;
  }

 private:
  size_t max_length_;
  std::string line_;
  bool overlong_ = false;
  size_t wire_bytes_ = 0;
};

class SerialLink : public CountLink {
 public:
  /// Starts the reader thread; `on_sample` runs on `executor`'s thread. Throws
  /// std::invalid_argument for an empty device or an unsupported baud rate.
  SerialLink(const SerialSettings& settings, Executor& executor, Diagnostics& diagnostics, SampleHandler on_sample);
  /// Stops and joins the reader thread; samples still queued on the executor are dropped.
  ~SerialLink() override;
  SerialLink(const SerialLink&) = delete;
  SerialLink& operator=(const SerialLink&) = delete;

  std::string describe() const override;
  bool connected() const { return connected_.load(); }

 private:
  void run();
  bool wait_or_stop(int timeout_ms);  // false when stopping
  void handle_line(std::string_view line, bool overlong, size_t wire_bytes, StampNs arrival);

  SerialSettings settings_;
  Executor& executor_;
  Diagnostics& diagnostics_;
  std::shared_ptr<SampleHandler> handler_;
  SequenceTracker sequence_;
  StampNs last_stamp_ = 0;
  std::atomic<bool> connected_{false};
  std::atomic<bool> stopping_{false};
  int wake_pipe_[2] = {-1, -1};
  std::thread thread_;
};

}  // namespace proxfusion::finger_sensing
