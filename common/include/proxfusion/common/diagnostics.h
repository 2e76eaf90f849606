#pragma once
// Health and counters of one service, published by its heartbeat. Counters are named after what
// they count ("malformed/rt/camera/points", "dropped/rt/finger/state", "tags/none_in_view") and
// only ever increase; they are safe to bump from any thread.
#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace proxfusion {

enum class Health : uint8_t { kStarting = 0, kOk = 1, kWarn = 2, kError = 3, kStopping = 4 };

const char* to_string(Health health);

class Counter {
 public:
  void increment(uint64_t by = 1) { value_.fetch_add(by, std::memory_order_relaxed); }
  uint64_t value() const { return value_.load(std::memory_order_relaxed); }

 private:
  std::atomic<uint64_t> value_{0};
};

class Diagnostics {
 public:
  /// The counter with this name, created at zero on first use. The reference stays valid.
  Counter& counter(const std::string& name);
  /// Shorthand: counter(name).increment().
  void count(const std::string& name, uint64_t by = 1) { counter(name).increment(by); }
  uint64_t value(const std::string& name) const;

  void set_health(Health health, const std::string& message = {});
  Health health() const;
  std::string message() const;

  /// Every counter, sorted by name.
  std::vector<std::pair<std::string, uint64_t>> snapshot() const;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::unique_ptr<Counter>> counters_;
  Health health_ = Health::kStarting;
  std::string message_;
};

}  // namespace proxfusion
