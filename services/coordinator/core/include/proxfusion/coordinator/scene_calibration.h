#pragma once
// Table I, the scene-calibration experiment (the paper's Algorithm 1 around the fingers'
// find_object_centroid), on a Lab. Per seed: reset the scene, clear the calibration, show the
// wrist tag to the camera until the AR-tag extrinsics settle, move the arm out of view, average
// the cubes' vision centroids over a few frames, then verify cubes one by one with the fingers,
// adding each vision/touch pair to the calibration and measuring, after each, the offset of every
// vision centroid seen through the corrected extrinsics to its true centroid.
//
// Seeds are run in order; each try of a seed is recorded in the progress store before it starts
// and each finished seed right after, so a restarted coordinator resumes with the seed it was
// on, from that seed's start (the scene is reset), and a seed that fails is tried again up to
// `seed_attempts` times. A seed that fails every try is in the report as failed, never dropped.
#include <string>
#include <vector>

#include "coordinator.pb.h"
#include "proxfusion/common/durable_store.h"
#include "proxfusion/coordinator/lab.h"
#include "proxfusion/coordinator/scene_calibration_report.h"
#include "report.pb.h"

namespace proxfusion::coordinator {

/// The cubes in `frames`: tracks whose latest label is a cube label (`cube_labels`, or "cube"
/// when empty), standing on the table (centroid between 0 and 3 cube sizes above the plane,
/// when there is one) and seen in at least a third of the frames; their camera-frame centroids
/// averaged over the frames they appear in.
std::vector<VisionCube> select_cubes(const std::vector<VisionFrame>& frames, const std::optional<TablePlane>& table,
                                     const pb::SceneCalibrationExperiment& settings);

/// One try of one seed. Throws LabError when a step fails (the partial run is lost: the seed is
/// tried again from its start), LabStopped when stopping.
pb::SeedRun run_scene_calibration_seed(Lab& lab, const pb::SceneCalibrationExperiment& settings, uint32_t seed,
                                       uint32_t index, uint32_t count);

/// One Table I seed on `scene` before another experiment (which shares the robot, so the
/// correction holds for it): tried up to settings.seed_attempts times; its offsets before and
/// after, or the last try's failure (the experiment then runs on the raw extrinsics). Throws
/// LabStopped when stopping.
pb::SeedCalibration calibrate_before(Lab& lab, const pb::SceneCalibrationExperiment& settings, const std::string& scene,
                                     uint32_t seed, uint32_t index, uint32_t count, const std::string& before_what);

/// Every seed (the settings' seeds, 1-5 when none), resuming from `progress_store`; returns the
/// report (rows over the completed seeds; failed seeds listed). The store is left in place with
/// every seed finished (a rerun reports them without running them again); the caller removes it
/// when the whole job is done. Throws LabStopped when stopping (progress kept for the next start).
pb::SceneCalibrationReport run_scene_calibration(Lab& lab, const pb::SceneCalibrationExperiment& settings,
                                                 const DurableStore& progress_store);

/// The update names of Table I, by CalibrationState::update.
const char* update_name(int update);

}  // namespace proxfusion::coordinator
