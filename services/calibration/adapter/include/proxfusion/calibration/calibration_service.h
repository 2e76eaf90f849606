#pragma once
// The calibration service: holds the vision/touch centroid pairs, computes the correction of the
// camera-to-robot transform (correction.h), applies it to the raw extrinsics from the AR tag and
// publishes the corrected X_BaseCamera (reliable, TRANSIENT_LOCAL) with its status. Every change
// is persisted (common durable_store.h), so a restarted service resumes with the same correction.
//
// Goals (rt/calibration/goal): ADD_PAIRS (a pair for an object already held replaces it),
// CLEAR, RECOMPUTE. Each goal gets ACCEPTED feedback and exactly one result with its id; a goal
// id seen before gets its earlier result again (a caller that lost the reply can retry).
#include <memory>

#include "calibration.pb.h"
#include "proxfusion/transport/service_main.h"

namespace proxfusion::calibration {

class CalibrationService {
 public:
  CalibrationService(ServiceContext& context, const pb::CalibrationConfig& config);
  ~CalibrationService();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace proxfusion::calibration
