#include "proxfusion/common/log.h"

#include <cstdio>
#include <ctime>
#include <mutex>

namespace proxfusion::log {
namespace {

std::atomic<int> g_level{static_cast<int>(Level::kInfo)};
std::mutex g_mutex;  // guards g_program and the write, so lines from threads do not interleave
std::string g_program = "proxfusion";

const char* basename_of(const char* path) {
  const char* base = path;
  for (const char* p = path; *p; ++p) {
    if (*p == '/') base = p + 1;
  }
  return base;
}

char level_letter(Level level) {
  switch (level) {
    case Level::kDebug:
      return 'D';
    case Level::kInfo:
      return 'I';
    case Level::kWarn:
      return 'W';
    case Level::kError:
      return 'E';
  }
  return '?';
}

int64_t steady_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

void set_program_name(const std::string& name) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_program = name;
}

void set_level(Level level) { g_level.store(static_cast<int>(level)); }

bool set_level(const std::string& level) {
  if (level == "debug")
    set_level(Level::kDebug);
  else if (level == "info")
    set_level(Level::kInfo);
  else if (level == "warn")
    set_level(Level::kWarn);
  else if (level == "error")
    set_level(Level::kError);
  else
    return false;
  return true;
}

bool enabled(Level level) { return static_cast<int>(level) >= g_level.load(std::memory_order_relaxed); }

Line::Line(Level level, const char* file, int line) : level_(level), file_(file), line_(line) {}

Line::~Line() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  const int millis =
      static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char when[32];
  std::strftime(when, sizeof(when), "%Y-%m-%dT%H:%M:%S", &utc);
  std::lock_guard<std::mutex> lock(g_mutex);
  std::fprintf(stderr, "%s.%03dZ %c %s] %s  (%s:%d)\n", when, millis, level_letter(level_), g_program.c_str(),
               stream_.str().c_str(), basename_of(file_), line_);
  std::fflush(stderr);
}

bool Throttle::allow(uint64_t* suppressed) {
  const int64_t now = steady_now_ns();
  int64_t next = next_ns_.load();
  if (now >= next && next_ns_.compare_exchange_strong(next, now + period_ns_)) {
    *suppressed = suppressed_.exchange(0);
    return true;
  }
  suppressed_.fetch_add(1);
  return false;
}

}  // namespace proxfusion::log
