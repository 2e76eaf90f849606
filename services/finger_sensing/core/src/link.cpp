#include "proxfusion/finger_sensing/link.h"

namespace proxfusion::finger_sensing {

SequenceTracker::Observation SequenceTracker::observe(uint32_t sequence) {
  Observation observation;
  if (have_last_) {
    // Forward distance modulo 2^32: the counter wraps.
    const uint32_t ahead = sequence - last_;
    if (ahead == 0) return {Event::kDuplicate, 0};  // last_ unchanged
    if (ahead == 1) {
      observation.event = Event::kNext;
    } else if (ahead < 0x80000000u) {
      observation.event = Event::kGap;
      observation.lost = ahead - 1;
    } else {
      observation.event = Event::kRestart;
    }
  }
  have_last_ = true;
  last_ = sequence;
  return observation;
}

}  // namespace proxfusion::finger_sensing
