#pragma once
// A short history of stamped values (arm poses, gripper widths), for pairing a sample with the
// state at the sample's own time rather than with the latest state.
#include <deque>
#include <optional>

#include "proxfusion/common/geometry.h"
#include "proxfusion/common/time.h"

namespace proxfusion {

template <class T>
class TimeSeries {
 public:
  struct Entry {
    StampNs stamp;
    T value;
  };

  /// Keeps entries newer than `horizon_ns` before the newest one.
  explicit TimeSeries(StampNs horizon_ns = 2 * kNsPerSecond) : horizon_ns_(horizon_ns) {}

  /// Appends; an entry older than the newest one is dropped (returns false): streams are ordered.
  bool insert(StampNs stamp, const T& value) {
    if (!entries_.empty() && stamp < entries_.back().stamp) return false;
    entries_.push_back({stamp, value});
    while (entries_.size() > 2 && entries_.front().stamp < stamp - horizon_ns_) entries_.pop_front();
    return true;
  }

  bool empty() const { return entries_.empty(); }
  size_t size() const { return entries_.size(); }
  void clear() { entries_.clear(); }
  const Entry& newest() const { return entries_.back(); }
  const Entry& oldest() const { return entries_.front(); }

  /// The entries at or before and at or after `stamp`. Empty when `stamp` is outside the history
  /// or when the bracket is wider than `max_gap_ns`.
  std::optional<std::pair<const Entry*, const Entry*>> bracket(StampNs stamp, StampNs max_gap_ns) const {
    if (entries_.empty() || stamp < entries_.front().stamp || stamp > entries_.back().stamp) return std::nullopt;
    // Binary search for the first entry with stamp >= `stamp`.
    size_t lo = 0, hi = entries_.size() - 1;
    while (lo < hi) {
      const size_t mid = (lo + hi) / 2;
      if (entries_[mid].stamp < stamp)
        lo = mid + 1;
      else
        hi = mid;
    }
    const Entry* after = &entries_[lo];
    const Entry* before = (after->stamp == stamp || lo == 0) ? after : &entries_[lo - 1];
    if (after->stamp - before->stamp > max_gap_ns) return std::nullopt;
    return std::make_pair(before, after);
  }

 private:
  StampNs horizon_ns_;
  std::deque<Entry> entries_;
};

/// Fraction of the way from a to b at which `stamp` lies (0 when a and b coincide).
inline double bracket_fraction(StampNs a, StampNs b, StampNs stamp) {
  return b == a ? 0.0 : static_cast<double>(stamp - a) / static_cast<double>(b - a);
}

/// Interpolated pose at `stamp`, or nothing when the history does not bracket it within max_gap.
inline std::optional<Isometry3> pose_at(const TimeSeries<Isometry3>& history, StampNs stamp, StampNs max_gap_ns) {
  const auto b = history.bracket(stamp, max_gap_ns);
  if (!b) return std::nullopt;
  return interpolate(b->first->value, b->second->value, bracket_fraction(b->first->stamp, b->second->stamp, stamp));
}

/// Interpolated scalar at `stamp`.
inline std::optional<double> value_at(const TimeSeries<double>& history, StampNs stamp, StampNs max_gap_ns) {
  const auto b = history.bracket(stamp, max_gap_ns);
  if (!b) return std::nullopt;
  const double t = bracket_fraction(b->first->stamp, b->second->stamp, stamp);
  return (1.0 - t) * b->first->value + t * b->second->value;
}

}  // namespace proxfusion
