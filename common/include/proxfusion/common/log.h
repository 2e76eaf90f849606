#pragma once
// One logging facade for every service and tool. Lines go to stderr as
//   2026-12-14T01:02:03.123Z I perception] message  (file.cpp:42)
// Services never write to std::cout; tools print their results there.
#include <atomic>
#include <chrono>
#include <sstream>
#include <string>

namespace proxfusion::log {

enum class Level { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3 };

void set_program_name(const std::string& name);
void set_level(Level level);
/// Parses "debug", "info", "warn", "error"; returns false (level unchanged) otherwise.
bool set_level(const std::string& level);
bool enabled(Level level);

/// One log line; written when destroyed.
class Line {
 public:
  Line(Level level, const char* file, int line);
  ~Line();
  Line(const Line&) = delete;
  Line& operator=(const Line&) = delete;
  std::ostream& stream() { return stream_; }

 private:
  Level level_;
  const char* file_;
  int line_;
  std::ostringstream stream_;
};

/// Lets through at most one message per period; counts the ones it suppressed, so the next line
/// that passes can say how many were dropped. One instance per call site (see PF_LOG_THROTTLED).
class Throttle {
 public:
  explicit Throttle(double period_s) : period_ns_(static_cast<int64_t>(period_s * 1e9)) {}
  /// True when a message may be logged now; `suppressed` receives the count since the last one.
  bool allow(uint64_t* suppressed);

 private:
  int64_t period_ns_;
  std::atomic<int64_t> next_ns_{0};
  std::atomic<uint64_t> suppressed_{0};
};

}  // namespace proxfusion::log

#define PF_LOG(level)                                                    \
  if (!::proxfusion::log::enabled(::proxfusion::log::Level::k##level)) { \
  } else                                                                 \
    ::proxfusion::log::Line(::proxfusion::log::Level::k##level, __FILE__, __LINE__).stream()

#define PF_LOG_CONCAT_INNER(a, b) a##b
#define PF_LOG_CONCAT(a, b) PF_LOG_CONCAT_INNER(a, b)

/// Logs at most once per `period_s` seconds from this call site (for per-sample callbacks).
#define PF_LOG_THROTTLED(level, period_s) \
  PF_LOG_THROTTLED_IMPL(level, period_s, PF_LOG_CONCAT(pf_throttle_, __LINE__), PF_LOG_CONCAT(pf_suppressed_, __LINE__))
#define PF_LOG_THROTTLED_IMPL(level, period_s, throttle, suppressed)                                     \
  static ::proxfusion::log::Throttle throttle{period_s};                                                 \
  uint64_t suppressed = 0;                                                                               \
  if (!::proxfusion::log::enabled(::proxfusion::log::Level::k##level) || !throttle.allow(&suppressed)) { \
  } else                                                                                                 \
    ::proxfusion::log::Line(::proxfusion::log::Level::k##level, __FILE__, __LINE__).stream()             \
        << (suppressed ? "(" + std::to_string(suppressed) + " similar suppressed) " : std::string())
