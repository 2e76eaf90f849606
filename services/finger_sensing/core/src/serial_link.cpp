#include "proxfusion/finger_sensing/serial_link.h"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "proxfusion/common/log.h"

namespace proxfusion::finger_sensing {

namespace {

struct BaudRate {
  uint32_t baud;
  speed_t speed;
};
constexpr BaudRate kBaudRates[] = {
    {1200, B1200},       {2400, B2400},       {4800, B4800},       {9600, B9600},       {19200, B19200},
    {38400, B38400},     {57600, B57600},     {115200, B115200},   {230400, B230400},   {460800, B460800},
    {500000, B500000},   {576000, B576000},   {921600, B921600},   {1000000, B1000000}, {1152000, B1152000},
    {1500000, B1500000}, {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000}, {3500000, B3500000},
    {4000000, B4000000},
};

bool speed_of(uint32_t baud, speed_t* speed) {
  for (const BaudRate& rate : kBaudRates) {
    if (rate.baud == baud) {
      *speed = rate.speed;
      return true;
    }
  }
  return false;
}

bool is_separator(char ch) { return ch == ' ' || ch == '\t' || ch == ','; }

// strerror() is not thread-safe, and the reader thread reports errors.
std::string error_text(int error) {
  char buffer[256];
  return strerror_r(error, buffer, sizeof(buffer));  // the GNU strerror_r returns the text
}

}  // namespace

bool is_supported_baud(uint32_t baud) {
  speed_t speed;
  return speed_of(baud, &speed);
}

ParsedLine parse_frame_line(std::string_view line) {
  ParsedLine out;
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  size_t i = 0;
  while (i < line.size() && is_separator(line[i])) ++i;
  if (i == line.size()) {
    out.kind = LineKind::kEmpty;
    return out;
  }
  if (line[i] == '#') {
    out.kind = LineKind::kComment;
    return out;
  }
  // Fields: 1 sequence + 16 counts, all unsigned decimal.
  uint64_t values[kSensors + 1];
  size_t fields = 0;
  while (i < line.size()) {
    const size_t start = i;
    uint64_t value = 0;
    while (i < line.size() && !is_separator(line[i])) {
      const char ch = line[i];
      if (ch < '0' || ch > '9') {
        out.kind = LineKind::kMalformed;
        out.problem = "unexpected character '" + std::string(1, ch) + "' at column " + std::to_string(i + 1);
        return out;
      }
      if (i - start >= 10) {
        out.kind = LineKind::kMalformed;
        out.problem = "number too long at column " + std::to_string(start + 1);
        return out;
      }
      value = value * 10 + static_cast<uint64_t>(ch - '0');
      ++i;
    }
    if (fields < kSensors + 1) values[fields] = value;
    ++fields;
    while (i < line.size() && is_separator(line[i])) ++i;
  }
  if (fields < kSensors + 1) {
    out.kind = LineKind::kShortFrame;
    out.problem = std::to_string(fields) + " fields, 17 expected";
    return out;
  }
  if (fields > kSensors + 1) {
    out.kind = LineKind::kLongFrame;
    out.problem = std::to_string(fields) + " fields, 17 expected";
    return out;
  }
  if (values[0] > 0xFFFFFFFFull) {
    out.kind = LineKind::kMalformed;
    out.problem = "sequence number above 4294967295";
    return out;
  }
  out.sequence = static_cast<uint32_t>(values[0]);
  for (int k = 0; k < kSensors; ++k) {
    if (values[k + 1] > kMaxCount) {
      out.kind = LineKind::kMalformed;
      out.problem = "count " + std::to_string(k) + " above 65535";
      return out;
    }
    out.counts[k] = static_cast<uint32_t>(values[k + 1]);
  }
  out.kind = LineKind::kFrame;
  return out;
}

SerialLink::SerialLink(const SerialSettings& settings, Executor& executor, Diagnostics& diagnostics,
                       SampleHandler on_sample)
    : settings_(settings),
      executor_(executor),
      diagnostics_(diagnostics),
      handler_(std::make_shared<SampleHandler>(std::move(on_sample))) {
  if (settings_.device.empty()) throw std::invalid_argument("serial link: no device");
  if (!is_supported_baud(settings_.baud)) {
    throw std::invalid_argument("serial link: unsupported baud rate " + std::to_string(settings_.baud));
  }
  if (pipe2(wake_pipe_, O_CLOEXEC | O_NONBLOCK) != 0) throw std::runtime_error("serial link: pipe2 failed");
  // Create every counter now, so that the heartbeat lists them at zero from the start.
  for (const char* name : {"bytes", "frames", "connects", "disconnects", "open_failures", "silent_reconnects",
                           "malformed_lines", "short_frames", "long_frames", "overlong_lines", "truncated_lines",
                           "comment_lines", "sequence_gaps", "lost_frames", "duplicate_frames", "sequence_restarts"}) {
    diagnostics_.counter(std::string("serial/") + name);
  }
  thread_ = std::thread([this] { run(); });
}

SerialLink::~SerialLink() {
  stopping_ = true;
  const char byte = 1;
  (void)!write(wake_pipe_[1], &byte, 1);
  if (thread_.joinable()) thread_.join();
  handler_.reset();  // tasks already posted find it gone
  close(wake_pipe_[0]);
  close(wake_pipe_[1]);
}

std::string SerialLink::describe() const {
  return "serial " + settings_.device + " @ " + std::to_string(settings_.baud) + " baud";
}

bool SerialLink::wait_or_stop(int timeout_ms) {
  pollfd fd{wake_pipe_[0], POLLIN, 0};
  poll(&fd, 1, timeout_ms);
  return !stopping_;
}

void SerialLink::run() {
  const int reconnect_ms = static_cast<int>(settings_.reconnect_period_s * 1000.0);
  const StampNs silence_ns = from_seconds(settings_.silence_timeout_s);
  LineSplitter splitter(settings_.max_line_length);
  char buffer[4096];
  while (!stopping_) {
    const int fd = open(settings_.device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
      diagnostics_.count("serial/open_failures");
      PF_LOG_THROTTLED(Warn, 10.0) << "cannot open " << settings_.device << ": " << error_text(errno)
                                   << "; retrying every " << settings_.reconnect_period_s << " s";
      if (!wait_or_stop(reconnect_ms)) break;
      continue;
    }
    termios tio{};
    if (tcgetattr(fd, &tio) == 0) {
      // Raw 8N1, no flow control, no echo; reads return what is there (poll waits).
      cfmakeraw(&tio);
      tio.c_cflag |= CLOCAL | CREAD;
      tio.c_cflag &= ~CRTSCTS;
      tio.c_cc[VMIN] = 0;
      tio.c_cc[VTIME] = 0;
      speed_t speed = B115200;
      speed_of(settings_.baud, &speed);
      cfsetispeed(&tio, speed);
      cfsetospeed(&tio, speed);
      if (tcsetattr(fd, TCSANOW, &tio) != 0) {
        PF_LOG_THROTTLED(Warn, 10.0) << "cannot configure " << settings_.device << ": " << error_text(errno);
      }
      // Bytes buffered before we opened would get wrong arrival stamps.
      tcflush(fd, TCIFLUSH);
    } else {
      PF_LOG_THROTTLED(Warn, 10.0) << settings_.device << " is not a tty (" << error_text(errno)
                                   << "); reading it as a byte stream";
    }
    diagnostics_.count("serial/connects");
    connected_ = true;
    PF_LOG(Info) << "connected to " << describe();
    splitter.discard_partial();
    StampNs last_byte = steady_now_ns();
    bool lost = false;
    while (!stopping_ && !lost) {
      pollfd fds[2] = {{fd, POLLIN, 0}, {wake_pipe_[0], POLLIN, 0}};
      const int ready = poll(fds, 2, 100);
      if (stopping_) break;
      if (ready < 0 && errno != EINTR) {
        lost = true;
        break;
      }
      if (fds[0].revents & POLLIN) {
        const ssize_t n = read(fd, buffer, sizeof(buffer));
        const StampNs arrival = wall_now_ns();
        if (n > 0) {
          last_byte = steady_now_ns();
          diagnostics_.count("serial/bytes", static_cast<uint64_t>(n));
          splitter.feed(buffer, static_cast<size_t>(n), [&](std::string_view line, bool overlong, size_t wire_bytes) {
            handle_line(line, overlong, wire_bytes, arrival);
          });
        } else if (n == 0 || (errno != EAGAIN && errno != EINTR)) {
          lost = true;  // end of file, EIO (a pty whose other side closed), a USB device unplugged
        }
      } else if (fds[0].revents & (POLLERR | POLLHUP | POLLNVAL)) {
        lost = true;
      }
      if (!lost && silence_ns > 0 && steady_now_ns() - last_byte > silence_ns) {
        diagnostics_.count("serial/silent_reconnects");
        PF_LOG_THROTTLED(Warn, 10.0) << "nothing from " << settings_.device << " for " << settings_.silence_timeout_s
                                     << " s; reopening it";
        lost = true;
      }
    }
    close(fd);
    connected_ = false;
    if (splitter.discard_partial()) diagnostics_.count("serial/truncated_lines");
    if (stopping_) break;
    diagnostics_.count("serial/disconnects");
    PF_LOG(Warn) << "lost " << settings_.device << "; reconnecting";
    if (!wait_or_stop(reconnect_ms)) break;
  }
}

void SerialLink::handle_line(std::string_view line, bool overlong, size_t wire_bytes, StampNs arrival) {
  if (overlong) {
    diagnostics_.count("serial/overlong_lines");
    PF_LOG_THROTTLED(Warn, 5.0) << "dropped a line longer than " << settings_.max_line_length << " bytes";
    return;
  }
  const ParsedLine parsed = parse_frame_line(line);
  // PF_LOG_THROTTLED keeps a static per call site: each case has its own block.
  switch (parsed.kind) {
    case LineKind::kEmpty:
      return;
    case LineKind::kComment: {
      diagnostics_.count("serial/comment_lines");
      PF_LOG(Debug) << "board: " << line;
      return;
    }
    case LineKind::kShortFrame: {
      diagnostics_.count("serial/short_frames");
      PF_LOG_THROTTLED(Warn, 5.0) << "dropped a short frame (" << parsed.problem << ")";
      return;
    }
    case LineKind::kLongFrame: {
      diagnostics_.count("serial/long_frames");
      PF_LOG_THROTTLED(Warn, 5.0) << "dropped a long frame (" << parsed.problem << ")";
      return;
    }
    case LineKind::kMalformed: {
      diagnostics_.count("serial/malformed_lines");
      PF_LOG_THROTTLED(Warn, 5.0) << "dropped a malformed line (" << parsed.problem << ")";
      return;
    }
    case LineKind::kFrame:
      break;
  }
  const SequenceTracker::Observation seq = sequence_.observe(parsed.sequence);
  switch (seq.event) {
    case SequenceTracker::Event::kDuplicate:
      diagnostics_.count("serial/duplicate_frames");
      return;
    case SequenceTracker::Event::kGap: {
      diagnostics_.count("serial/sequence_gaps");
      diagnostics_.count("serial/lost_frames", seq.lost);
      PF_LOG_THROTTLED(Warn, 5.0) << "lost " << seq.lost << " frames before frame " << parsed.sequence;
      break;
    }
    case SequenceTracker::Event::kRestart: {
      diagnostics_.count("serial/sequence_restarts");
      PF_LOG(Info) << "the board's frame counter restarted at " << parsed.sequence;
      break;
    }
    case SequenceTracker::Event::kFirst:
    case SequenceTracker::Event::kNext:
      break;
  }
  diagnostics_.count("serial/frames");
  RawSample sample;
  sample.sequence = parsed.sequence;
  sample.counts = parsed.counts;
  // The board sampled before it sent the line: take off the line's time on the wire (8N1: 10 bits
  // a byte). Stamps stay strictly increasing even if the host clock steps back.
  StampNs stamp = arrival;
  if (settings_.compensate_transmission_time) {
    stamp -= static_cast<StampNs>(wire_bytes) * 10 * kNsPerSecond / settings_.baud;
  }
  if (stamp <= last_stamp_) stamp = last_stamp_ + 1;
  last_stamp_ = stamp;
  sample.stamp = stamp;
  std::weak_ptr<SampleHandler> weak = handler_;
  executor_.post([weak, sample] {
    if (auto handler = weak.lock()) (*handler)(sample);
  });
}

}  // namespace proxfusion::finger_sensing
