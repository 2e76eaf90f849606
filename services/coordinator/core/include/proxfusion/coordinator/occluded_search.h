#pragma once
// The occluded search (the paper's §V.C, Fig. 7), on a Lab: objects in a basket that the camera
// cannot see inside, found by exploration's `search_region`. Optionally one Table I seed on the
// cubes first (the basket scenes share the cubes scene's camera, tag bracket and robot, so the
// correction holds). Then per scene and seed, one search:
//   1. the scene reset, the arm out of view, the truth of that moment (for scoring only);
//   2. the region: the container's cluster in perception's objects (base frame, through the
//      corrected extrinsics), its box shrunk by the wall thickness and a margin, its floor's top
//      from the table plane; or the scene's region from the config;
//   3. search_region over the region;
//   4. ground truth judges what it reported, here only: a true object is found when a reported
//      centre lies within `found_distance` (3D) of its true centre (its axis at half its height:
//      the object frame's origin, which is its bottom centre, raised by half its extent, the same
//      centre search_region estimates); reports left over are false detections.
//
// Each finished search is saved in the progress store, and each try is counted there before it
// starts; a restarted coordinator goes on with the search it was on, from its start (scene
// reset). A search that cannot run to its end (a service that does not answer, vision without
// the container, a behaviour that fails or times out) is tried again up to scene_calibration's
// `seed_attempts` times, then recorded as failed: it stays in the counts, its objects not found.
#include <optional>
#include <string>
#include <vector>

#include "coordinator.pb.h"
#include "proxfusion/common/durable_store.h"
#include "proxfusion/coordinator/lab.h"
#include "report.pb.h"

namespace proxfusion::coordinator {

/// An axis-aligned box in the base frame (m).
struct SearchRegion {
  Vector3 min = Vector3::Zero(), max = Vector3::Zero();
};

/// The container as vision saw it over a few frames: the track chosen as the container in the
/// most frames, its box (base frame, through the extrinsics perception used) averaged over those
/// frames, and the table's height under its centre.
struct VisionContainer {
  bool seen = false;
  uint32_t frames = 0;
  SearchRegion outer;  ///< the box of its visible points: the outer walls, up to the rim
  double table_z = 0.0;
};

/// The container in `frames`: a cluster labelled one of `container_labels`, or else (none is)
/// the cluster with the largest footprint whose sides are within the container size bounds.
/// The table height is the plane's under the box's centre (0 without a plane).
VisionContainer vision_container(const std::vector<VisionFrame>& frames, const std::optional<TablePlane>& table,
                                 const pb::OccludedSearchExperiment& settings);

/// The inner box to search from vision's container: x and y in by wall thickness + margin on
/// every side; z from the floor's top (table + floor thickness) to the rim. Throws LabError when
/// the walls leave nothing to search.
SearchRegion region_from_vision(const VisionContainer& container, const pb::OccludedSearchExperiment& settings);

/// A true object to find (evaluation only): every object of the truth but the container.
struct TrueTarget {
  std::string id, label;
  Vector3 centre = Vector3::Zero();  ///< base: its axis at half its height
  Vector3 extent = Vector3::Zero();  ///< axis-aligned in base (m)
  Isometry3 X_BaseObject = Isometry3::Identity();
};
std::vector<TrueTarget> true_targets(const GroundTruth& truth, const pb::OccludedSearchExperiment& settings);

/// An object's own-frame extent as an axis-aligned extent in base: the box of that extent turned
/// by the object's yaw, except for shapes round in plan (own x and y extents within 1 mm: the
/// cylinders of the shaker and the can), whose extent does not turn.
Vector3 extent_in_base(const Vector3& own_extent, const Isometry3& X_BaseObject);

/// Matches reports to true objects one to one (nearest pairs first, within the association
/// distance) and scores both: found, errors, labels, false detections. Fills the record's
/// targets, findings and false_detections.
void score_findings(const std::vector<TrueTarget>& targets, const std::vector<FoundObject>& reported,
                    const pb::OccludedSearchExperiment& settings, pb::OccludedSearchRecord* record);

/// The descents search_region reports ("descent_000" points, "descent_000_kind" values), in order.
std::vector<pb::OccludedDescent> descents_of(const BehaviourReply& reply);

/// One try of one search. Writes its PNG under `report_dir` when the settings ask. Throws
/// LabError when a step fails, LabStopped when stopping.
pb::OccludedSearchRecord run_occluded_search_once(Lab& lab, const pb::OccludedSearchExperiment& settings,
                                                  const pb::SceneCalibrationExperiment& poses,
                                                  const pb::OccludedScene& scene, uint32_t seed, uint32_t index,
                                                  uint32_t count, const std::string& report_dir);

/// Every scene's seeds (1 when a scene lists none), resuming from `progress_store`. The store is
/// left in place (the caller removes it when the whole job is done). Throws LabStopped when
/// stopping (progress kept).
pb::OccludedSearchReport run_occluded_search(Lab& lab, const pb::OccludedSearchExperiment& settings,
                                             const pb::SceneCalibrationExperiment& calibration,
                                             const DurableStore& progress_store, const std::string& report_dir);

/// The rows ("all", then one per scene in the order the records first name them) from the
/// report's records.
void summarize(pb::OccludedSearchReport* report);

}  // namespace proxfusion::coordinator
