#pragma once
// Accumulated proximity clouds ("scans"): a caller starts one under an id, every finger reading
// adds its in-range points while it is active, the caller stops it and fetches the cloud. One
// scan at a time; starting another replaces it.
#include <string>
#include <vector>

#include "proxfusion/finger_sensing/finger_processor.h"

namespace proxfusion::finger_sensing {

class ScanAccumulator {
 public:
  explicit ScanAccumulator(size_t max_points) : max_points_(max_points) {}

  /// Clears and starts accumulating under `id`.
  void start(const std::string& id);
  /// Stops accumulating; the cloud is kept for fetching.
  void stop() { active_ = false; }
  /// Adds the reading's points when active. Returns the points that did not fit (max_points).
  size_t add(const FingerReading& reading);

  bool active() const { return active_; }
  bool exists() const { return exists_; }
  const std::string& id() const { return id_; }
  uint32_t sample_count() const { return sample_count_; }
  const std::vector<ProximityPoint>& points() const { return points_; }
  uint64_t dropped_points() const { return dropped_; }

 private:
  size_t max_points_;
  std::string id_;
  bool active_ = false;
  bool exists_ = false;
  uint32_t sample_count_ = 0;
  uint64_t dropped_ = 0;
  std::vector<ProximityPoint> points_;
  std::vector<ProximityPoint> scratch_;
};

}  // namespace proxfusion::finger_sensing
