#pragma once
// Pairs each raw sample with the arm pose and gripper width at the SAMPLE's stamp (interpolated
// between the two states that bracket it), never with the latest state: the simulator runs ahead
// of the wall clock and the streams arrive in any interleaving. A sample waits until both
// histories reach past its stamp; it is unpairable (dropped and counted by reason) when:
//   before_history  it is older than the oldest state kept (the states started later);
//   gap             the bracketing states are further apart than max_state_gap;
//   timeout         no state past it arrived within max_wait of host time after the sample did
//                   (a stream stopped). Host time, not sample time: a simulator in fast mode
//                   publishes bursts, and one topic's burst may arrive well ahead of another's
//                   in sample time while only milliseconds apart on the host;
//   overflow        more than max_pending samples are waiting.
#include <functional>
#include <string>

#include "proxfusion/common/time_series.h"
#include "proxfusion/finger_sensing/types.h"

namespace proxfusion::finger_sensing {

struct PairingSettings {
  StampNs max_state_gap_ns = 100'000'000;
  StampNs max_wait_ns = 1'000'000'000;  ///< host time
  size_t max_pending = 2000;
  StampNs history_ns = 2 * kNsPerSecond;
};

struct PairedSample {
  RawSample raw;
  Isometry3 X_BaseTool = Isometry3::Identity();  ///< at raw.stamp
  double width = 0.0;                            ///< pad-to-pad opening at raw.stamp, m
  StampNs arm_stamp = 0;                         ///< the nearer of the two arm states interpolated
};

struct PairingStats {
  uint64_t paired = 0;
  uint64_t before_history = 0;
  uint64_t gap = 0;
  uint64_t timeout = 0;
  uint64_t overflow = 0;
  uint64_t out_of_order_samples = 0;  ///< not newer than the previous sample: dropped
  uint64_t out_of_order_states = 0;   ///< arm or gripper state older than the previous one: dropped
  uint64_t unpaired() const { return before_history + gap + timeout + overflow; }
};

class StatePairer {
 public:
  using Output = std::function<void(const PairedSample&)>;

  /// `output` receives every paired sample, in stamp order, from inside the add_* calls.
  StatePairer(const PairingSettings& settings, Output output);

  /// `now_ns`: when the state or sample reached this host (steady clock), for the timeout.
  void add_arm(StampNs stamp, const Isometry3& X_BaseTool, StampNs now_ns);
  void add_gripper(StampNs stamp, double width, StampNs now_ns);
  void add_sample(const RawSample& sample, StampNs now_ns);

  const PairingStats& stats() const { return stats_; }
  size_t pending() const { return pending_.size(); }
  /// Why the last sample was unpairable ("gap", ...), for the log.
  const std::string& last_unpaired_reason() const { return last_reason_; }

 private:
  void drain();
  void unpaired(uint64_t* counter, const char* reason);

  PairingSettings settings_;
  Output output_;
  TimeSeries<Isometry3> arm_;
  TimeSeries<double> gripper_;
  struct Pending {
    RawSample sample;
    StampNs received_ns = 0;  // host steady clock
  };
  std::deque<Pending> pending_;
  StampNs now_ns_ = 0;
  StampNs last_sample_stamp_ = 0;
  bool have_sample_ = false;
  PairingStats stats_;
  std::string last_reason_;
};

}  // namespace proxfusion::finger_sensing
