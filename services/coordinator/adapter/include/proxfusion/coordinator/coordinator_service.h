#pragma once
// The coordinator: sequences the scene-calibration experiment (Table I) across the services and
// writes its report. For each seed: reset the simulated scene, clear the calibration, show the
// wrist tag to the camera until the AR-tag extrinsics settle, move the arm out of view, collect
// vision centroids of the cubes, then verify cubes one by one with the exploration service's
// find_object_centroid, feeding each touched centroid to the calibration service and measuring
// the offset of every vision centroid after each update. Ground truth is read for evaluation
// only. Failed or silent behaviours are retried or skipped, never waited on forever. Finished
// seeds are persisted, so a restarted coordinator resumes with the next one.
#include <memory>

#include "coordinator.pb.h"
#include "proxfusion/transport/service_main.h"

namespace proxfusion::coordinator {

class CoordinatorService {
 public:
  CoordinatorService(ServiceContext& context, const pb::CoordinatorConfig& config);
  ~CoordinatorService();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace proxfusion::coordinator
