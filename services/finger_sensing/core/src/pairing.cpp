#include "proxfusion/finger_sensing/pairing.h"

namespace proxfusion::finger_sensing {

StatePairer::StatePairer(const PairingSettings& settings, Output output)
    : settings_(settings), output_(std::move(output)), arm_(settings.history_ns), gripper_(settings.history_ns) {}

void StatePairer::add_arm(StampNs stamp, const Isometry3& X_BaseTool, StampNs now_ns) {
  now_ns_ = std::max(now_ns_, now_ns);
  if (!arm_.insert(stamp, X_BaseTool)) ++stats_.out_of_order_states;
  drain();
}

void StatePairer::add_gripper(StampNs stamp, double width, StampNs now_ns) {
  now_ns_ = std::max(now_ns_, now_ns);
  if (!gripper_.insert(stamp, width)) ++stats_.out_of_order_states;
  drain();
}

void StatePairer::add_sample(const RawSample& sample, StampNs now_ns) {
  now_ns_ = std::max(now_ns_, now_ns);
  if (have_sample_ && sample.stamp <= last_sample_stamp_) {
    ++stats_.out_of_order_samples;
    return;
  }
  have_sample_ = true;
  last_sample_stamp_ = sample.stamp;
  pending_.push_back({sample, now_ns});
  while (pending_.size() > settings_.max_pending) {
    pending_.pop_front();
    unpaired(&stats_.overflow, "overflow");
  }
  drain();
}

void StatePairer::unpaired(uint64_t* counter, const char* reason) {
  ++*counter;
  last_reason_ = reason;
}

void StatePairer::drain() {
  while (!pending_.empty()) {
    const RawSample& sample = pending_.front().sample;
    const StampNs t = sample.stamp;
    const bool arm_past = !arm_.empty() && arm_.newest().stamp >= t;
    const bool gripper_past = !gripper_.empty() && gripper_.newest().stamp >= t;
    if (!arm_past || !gripper_past) {
      // Still waiting for a state at or after t; give up when none came within max_wait of
      // host time (the stream stopped).
      if (now_ns_ - pending_.front().received_ns > settings_.max_wait_ns) {
        pending_.pop_front();
        unpaired(&stats_.timeout, "timeout");
        continue;
      }
      return;
    }
    if (t < arm_.oldest().stamp || t < gripper_.oldest().stamp) {
      pending_.pop_front();
      unpaired(&stats_.before_history, "before_history");
      continue;
    }
    const auto arm = arm_.bracket(t, settings_.max_state_gap_ns);
    const std::optional<double> width = value_at(gripper_, t, settings_.max_state_gap_ns);
    if (!arm || !width) {
      pending_.pop_front();
      unpaired(&stats_.gap, "gap");
      continue;
    }
    PairedSample paired;
    paired.raw = sample;
    const auto [before, after] = *arm;
    paired.X_BaseTool = interpolate(before->value, after->value, bracket_fraction(before->stamp, after->stamp, t));
    paired.width = *width;
    paired.arm_stamp = (t - before->stamp <= after->stamp - t) ? before->stamp : after->stamp;
    pending_.pop_front();
    ++stats_.paired;
    output_(paired);
  }
}

}  // namespace proxfusion::finger_sensing
