#pragma once
// The exploration service: runs finger behaviours (Algorithm 1's find_object_centroid) as
// goal/feedback/result exchanges. One goal at a time: a goal that arrives while one runs is
// REJECTED; a goal id seen before gets its earlier result again. A behaviour runs on a worker
// thread against a Hand that speaks DDS: it commands the arm and gripper, waits for their state
// to report the end of each motion, and reads the finger state sampled after it. Cancel works at
// any step (the behaviour stops at its next wait); so does the goal's wall-clock timeout.
#include <memory>

#include "exploration.pb.h"
#include "proxfusion/transport/service_main.h"

namespace proxfusion::exploration {

class ExplorationService {
 public:
  ExplorationService(ServiceContext& context, const pb::ExplorationConfig& config);
  ~ExplorationService();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace proxfusion::exploration
