#include "proxfusion/finger_sensing/sim_link.h"

#include "proxfusion/common/log.h"
#include "proxfusion/finger_sensing/convert.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::finger_sensing {

SimLink::SimLink(Node& node, const std::string& topic, size_t queue_depth, SampleHandler on_sample)
    : node_(node), topic_(topic), on_sample_(std::move(on_sample)) {
  for (const char* name :
       {"sim/frames", "sim/sequence_gaps", "sim/lost_frames", "sim/duplicate_frames", "sim/sequence_restarts"}) {
    node_.diagnostics().counter(name);
  }
  node_.diagnostics().counter("malformed/" + topic_);
  subscription_ = node_.subscribe<proxfusion_msgs::msg::FingerRawCounts>(
      topic_, qos::kState, [this](const proxfusion_msgs::msg::FingerRawCounts& msg) { on_counts(msg); },
      SubscribeOptions{queue_depth});
}

void SimLink::on_counts(const proxfusion_msgs::msg::FingerRawCounts& msg) {
  Diagnostics& diagnostics = node_.diagnostics();
  RawSample sample;
  const std::string problem = to_raw_sample(msg, &sample);
  if (!problem.empty()) {
    diagnostics.count("malformed/" + topic_);
    PF_LOG_THROTTLED(Warn, 5.0) << "dropped a malformed sample on " << topic_ << ": " << problem;
    return;
  }
  const SequenceTracker::Observation seq = sequence_.observe(sample.sequence);
  switch (seq.event) {
    case SequenceTracker::Event::kDuplicate:
      diagnostics.count("sim/duplicate_frames");
      return;  // the same frame again: nothing new
    case SequenceTracker::Event::kGap: {
      diagnostics.count("sim/sequence_gaps");
      diagnostics.count("sim/lost_frames", seq.lost);
      PF_LOG_THROTTLED(Warn, 5.0) << "lost " << seq.lost << " frames before frame " << sample.sequence;
      break;
    }
    case SequenceTracker::Event::kRestart:
      diagnostics.count("sim/sequence_restarts");
      break;
    case SequenceTracker::Event::kFirst:
    case SequenceTracker::Event::kNext:
      break;
  }
  diagnostics.count("sim/frames");
  on_sample_(sample);
}

}  // namespace proxfusion::finger_sensing
