#pragma once
// Table II, the handle search (the paper's §V.B and §VI.B), on a Lab. Per seed: optionally one
// Table I seed on the cubes first (the scenes share the robot, so the corrected extrinsics hold
// for the mug), then the mug scene, then `trials_per_seed` trials, each:
//   1. the arm out of view; vision's objects over up to `vision_frames` frames: the cup's
//      centroid, and its handle where any frame saw it (perception's handle detection);
//   2. find_handle from the vision centroid, on every trial (so the proximity row is measured
//      even where vision found the handle, as the paper did);
//   3. ground truth judges both, here only: found = bearing within the tolerance of the true
//      handle's bearing about the cup's axis and point within the distance of its centre;
//   4. grasp_and_turn: the cup taken by the handle find_handle found and turned by a random
//      angle drawn from (seed, trial), which sets up the next trial.
// Before the first seed's first trial, one scan_object and a camera frame make the merged 360°
// cloud (Fig. 2 right), measured against the cup's true mesh.
//
// Every finished trial is saved in the progress store; a restarted coordinator resets the seed's
// scene and goes on with the next trial. A trial that cannot run to its end (a service that does
// not answer, vision without the cup) is tried again up to the scene calibration's
// `seed_attempts` times, then recorded as failed: it stays in the counts, never dropped.
#include <optional>
#include <string>
#include <vector>

#include "coordinator.pb.h"
#include "proxfusion/common/durable_store.h"
#include "proxfusion/coordinator/lab.h"
#include "report.pb.h"

namespace proxfusion::coordinator {

/// The true handle (evaluation only): the first object of the truth with one.
struct TrueHandle {
  std::string object_id;
  Vector3 axis = Vector3::Zero();    ///< the cup's axis at the table (its frame's origin), base
  Vector3 center = Vector3::Zero();  ///< base
  double bearing = 0.0;              ///< rad, of the centre about the axis, from base +x
  double yaw = 0.0;                  ///< rad, of the cup's frame about base +z
  uint32_t pixels_visible = 0;
};
std::optional<TrueHandle> true_handle(const GroundTruth& truth);

/// Vision's answer over a few frames: the cup is the track with a cup label seen most often; its
/// centroid and its model's axis are the means over the frames; its handle the mean of the
/// frames that saw one. The axis, not the centroid, is where find_handle starts: the centroid of
/// a cylinder's visible half lies 2r/π (2.8 cm for the mug) towards the camera.
struct VisionHandle {
  bool cup_seen = false;
  uint32_t frames_with_cup = 0;
  uint32_t frames_with_handle = 0;
  Vector3 centroid = Vector3::Zero();  ///< base, of the visible points (biased towards the camera)
  Vector3 axis = Vector3::Zero();      ///< base: the recognised model's axis, at the centroid's height
  bool handle = false;
  Vector3 point = Vector3::Zero();  ///< base
  double bearing = 0.0;             ///< rad about the cup's axis, from base +x
};
VisionHandle vision_handle(const std::vector<VisionFrame>& frames, const pb::HandleSearchExperiment& settings);

/// A method's answer scored against the truth.
pb::HandleEstimate score_handle(bool claimed, const Vector3& point, double bearing, const TrueHandle& truth,
                                const pb::HandleSearchExperiment& settings);

/// Signed difference a − b wrapped into (−π, π].
double angle_difference(double a, double b);

/// The turn (rad, signed) before trial `trial` + 1 of `seed`: uniform in [turn_min, turn_max]
/// degrees with a random sign, from (seed, trial) alone, so a resumed run turns as the first did.
double turn_for(uint32_t seed, uint32_t trial, const pb::HandleSearchExperiment& settings);

/// One try of one trial. Throws LabError when a step fails, LabStopped when stopping.
pb::HandleTrial run_handle_trial(Lab& lab, const pb::HandleSearchExperiment& settings,
                                 const pb::SceneCalibrationExperiment& poses, uint32_t seed, uint32_t trial,
                                 uint32_t trial_index, uint32_t trial_count);

/// The merged 360° cloud: camera points of the cup through both extrinsics and one scan_object,
/// measured against the true mesh; written as PCD and PNG under `report_dir`. Failures are
/// recorded in the figures' `failure`, never thrown (LabStopped passes through).
pb::MergedCloudFigures run_merged_cloud(Lab& lab, const pb::HandleSearchExperiment& settings,
                                        const pb::SceneCalibrationExperiment& poses, uint32_t seed,
                                        const std::string& report_dir);

/// Every seed's trials (the settings' seeds, 1 when none), resuming from `progress_store`; the
/// rows over every trial run. The store is left in place (the caller removes it when the whole
/// job is done). Throws LabStopped when stopping (progress kept).
pb::HandleSearchReport run_handle_search(Lab& lab, const pb::HandleSearchExperiment& settings,
                                         const pb::SceneCalibrationExperiment& calibration,
                                         const DurableStore& progress_store, const std::string& report_dir);

/// The rows, rates and medians of a report from its trial records (and the paper's figures).
void summarize(pb::HandleSearchReport* report);

}  // namespace proxfusion::coordinator
