#pragma once
// The sensor link: where raw frames come from. One interface, chosen by config: the simulator's
// count stream (adapter/sim_link.h, over DDS) or a sensor board on a serial tty (serial_link.h).
// Every link delivers RawSample frames to its handler on the service's executor thread, in the
// order it received them, and counts what it had to drop on the service's Diagnostics under
// "<kind>/..." (e.g. "serial/short_frames", "sim/lost_frames").
#include <cstdint>
#include <functional>
#include <string>

#include "proxfusion/finger_sensing/types.h"

namespace proxfusion::finger_sensing {

using SampleHandler = std::function<void(const RawSample&)>;

class CountLink {
 public:
  virtual ~CountLink() = default;
  /// "sim rt/sim/finger/counts", "serial /dev/ttyACM0 @ 115200", for the log.
  virtual std::string describe() const = 0;
};

/// Follows a frame counter: each frame is the next one, a gap (frames lost in between), a
/// duplicate (dropped), or a restart (the counter went back: the board rebooted).
class SequenceTracker {
 public:
  enum class Event { kFirst, kNext, kGap, kDuplicate, kRestart };
  struct Observation {
    Event event = Event::kFirst;
    uint32_t lost = 0;  ///< frames missing before this one (kGap)
  };
  Observation observe(uint32_t sequence);
  void reset() { have_last_ = false; }

 private:
  bool have_last_ = false;
  uint32_t last_ = 0;
};

}  // namespace proxfusion::finger_sensing
