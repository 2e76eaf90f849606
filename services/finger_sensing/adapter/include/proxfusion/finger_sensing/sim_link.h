#pragma once
// The simulator's count stream as a sensor link: FingerRawCounts on rt/sim/finger/counts (QoS
// "state": reliable), through a deep mailbox because the simulator publishes bursts in fast mode
// and every sample matters. Malformed samples are counted as "malformed/<topic>"; sequence gaps,
// duplicates and restarts as "sim/sequence_gaps", "sim/lost_frames", "sim/duplicate_frames",
// "sim/sequence_restarts"; delivered frames as "sim/frames".
#include <string>

#include "proxfusion/finger_sensing/link.h"
#include "proxfusion/transport/node.h"

namespace proxfusion::finger_sensing {

class SimLink : public CountLink {
 public:
  SimLink(Node& node, const std::string& topic, size_t queue_depth, SampleHandler on_sample);
  std::string describe() const override { return "sim " + topic_; }

 private:
  void on_counts(const proxfusion_msgs::msg::FingerRawCounts& msg);

  Node& node_;
  std::string topic_;
  SampleHandler on_sample_;
  SequenceTracker sequence_;
  Subscription subscription_;
};

}  // namespace proxfusion::finger_sensing
