#pragma once
// Time. Stamps are nanoseconds (int64) since the Unix epoch, in the clock of the data's source: a
// real device stamps with the host clock, the simulator with its own simulated clock (which runs
// faster than the wall in fast mode). Services compare stamps with stamps, never with the wall
// clock, except to notice that a peer has gone silent.
#include <chrono>
#include <cstdint>

namespace proxfusion {

using StampNs = int64_t;

constexpr StampNs kNsPerSecond = 1'000'000'000;

inline double to_seconds(StampNs ns) { return static_cast<double>(ns) * 1e-9; }
inline StampNs from_seconds(double seconds) { return static_cast<StampNs>(seconds * 1e9); }

/// Host wall clock (system_clock) now.
inline StampNs wall_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

/// Monotonic clock, for timeouts and rates measured on this host.
inline StampNs steady_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace proxfusion
