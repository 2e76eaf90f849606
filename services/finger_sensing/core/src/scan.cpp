#include "proxfusion/finger_sensing/scan.h"

namespace proxfusion::finger_sensing {

void ScanAccumulator::start(const std::string& id) {
  id_ = id;
  active_ = true;
  exists_ = true;
  sample_count_ = 0;
  dropped_ = 0;
  points_.clear();
}

size_t ScanAccumulator::add(const FingerReading& reading) {
  if (!active_) return 0;
  scratch_.clear();
  append_proximity_points(reading, &scratch_);
  if (scratch_.empty()) return 0;
  ++sample_count_;
  size_t dropped = 0;
  for (const ProximityPoint& point : scratch_) {
    if (points_.size() >= max_points_) {
      ++dropped;
      continue;
    }
    points_.push_back(point);
  }
  dropped_ += dropped;
  return dropped;
}

}  // namespace proxfusion::finger_sensing
