#include "proxfusion/coordinator/occluded_search.h"

#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "progress.h"
#include "proxfusion/common/filesystem.h"
#include "proxfusion/common/log.h"
#include "proxfusion/common/proto_geometry.h"
#include "proxfusion/coordinator/occluded_report.h"
#include "proxfusion/coordinator/scene_calibration.h"

namespace proxfusion::coordinator {

namespace {

constexpr const char* kExperiment = "occluded_search";
constexpr const char* kBehaviour = "search_region";
constexpr double kDeg = M_PI / 180.0;

double yaw_of(const Isometry3& X) { return std::atan2(X.linear()(1, 0), X.linear()(0, 0)); }

double footprint(const VisionFrame::Object& o) { return o.extent.x() * o.extent.y(); }

bool contains(const google::protobuf::RepeatedPtrField<std::string>& labels, const std::string& label) {
  return std::find(labels.begin(), labels.end(), label) != labels.end();
}

bool is_candidate(const std::string& label, const pb::OccludedSearchExperiment& e) {
  if (e.candidate_labels().empty())
    return label == "salt_shaker" || label == "005_tomato_soup_can" || label == "025_mug";
  return contains(e.candidate_labels(), label);
}

// The object of one frame taken as the container (null: none fits).
const VisionFrame::Object* container_in(const VisionFrame& frame, const pb::OccludedSearchExperiment& e) {
  const VisionFrame::Object* best = nullptr;
  for (const auto& o : frame.objects) {
    if (contains(e.container_labels(), o.label) && (!best || footprint(o) > footprint(*best))) best = &o;
  }
  if (best) return best;
  for (const auto& o : frame.objects) {
    const double small = std::min(o.extent.x(), o.extent.y()), large = std::max(o.extent.x(), o.extent.y());
    if (small < e.container_min_size() || large > e.container_max_size()) continue;
    if (!best || footprint(o) > footprint(*best)) best = &o;
  }
  return best;
}

std::string fingerprint_of(const pb::OccludedSearchExperiment& e, const pb::SceneCalibrationExperiment& c) {
  std::string a, b;
  google::protobuf::TextFormat::PrintToString(e, &a);
  google::protobuf::TextFormat::PrintToString(c, &b);
  return a + "\n--\n" + b;
}

const char* status_name(BehaviourReply::Status s) {
  switch (s) {
    case BehaviourReply::Status::kSucceeded:
      return "succeeded";
    case BehaviourReply::Status::kFailed:
      return "failed";
    case BehaviourReply::Status::kCancelled:
      return "cancelled";
    case BehaviourReply::Status::kTimedOut:
      return "timed out";
    case BehaviourReply::Status::kRejected:
      return "rejected";
    case BehaviourReply::Status::kNoAnswer:
      return "no answer";
  }
  return "?";
}

// A file name from a scene name or path: its stem, anything but letters, digits, '-' and '_'
// replaced.
std::string file_stem(const std::string& scene) {
  std::string stem = scene.substr(scene.find_last_of('/') + 1);
  stem = stem.substr(0, stem.find('.'));
  for (char& c : stem) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '_';
  }
  return stem.empty() ? "scene" : stem;
}

double value_or(const BehaviourReply& reply, const std::string& name, double otherwise) {
  const auto it = reply.values.find(name);
  return it == reply.values.end() ? otherwise : it->second;
}

// The container's truth (evaluation only): its inner box axis-aligned in base (its outer extent
// turned by its yaw, in by the wall), and its floor's top (its bottom + floor_thickness: the
// simulator's basket floor is as thick as its walls).
struct TrueContainer {
  bool known = false;
  SearchRegion inner;
  double yaw = 0.0;
  Isometry3 X_BaseObject = Isometry3::Identity();
};

TrueContainer true_container(const GroundTruth& truth, const pb::OccludedSearchExperiment& e) {
  TrueContainer c;
  for (const auto& o : truth.objects) {
    if (o.id != e.container_id()) continue;
    const Vector3 bottom = o.X_BaseObject.translation();
    const Vector3 half = 0.5 * extent_in_base(o.extent, o.X_BaseObject);
    const Vector3 wall(e.wall_thickness(), e.wall_thickness(), 0.0);
    c.known = true;
    c.yaw = yaw_of(o.X_BaseObject);
    c.X_BaseObject = o.X_BaseObject;
    c.inner.min = Vector3(bottom.x() - half.x(), bottom.y() - half.y(), bottom.z() + e.floor_thickness()) + wall;
    c.inner.max = Vector3(bottom.x() + half.x(), bottom.y() + half.y(), bottom.z() + o.extent.z()) - wall;
  }
  return c;
}

}  // namespace

VisionContainer vision_container(const std::vector<VisionFrame>& frames, const std::optional<TablePlane>& table,
                                 const pb::OccludedSearchExperiment& e) {
  // The container: the track chosen in the most frames (perception's tracker keeps a track's id
  // across frames); its box averaged over the frames it was chosen in.
  std::map<uint32_t, int> chosen;
  for (const auto& f : frames) {
    if (const auto* o = container_in(f, e)) ++chosen[o->track_id];
  }
  VisionContainer c;
  if (chosen.empty()) return c;
  const uint32_t track = std::max_element(chosen.begin(), chosen.end(), [](const auto& a, const auto& b) {
                           return a.second < b.second;
                         })->first;
  Vector3 min_sum = Vector3::Zero(), max_sum = Vector3::Zero();
  for (const auto& f : frames) {
    const auto* o = container_in(f, e);
    if (!o || o->track_id != track) continue;
    min_sum += o->box_center - 0.5 * o->extent;
    max_sum += o->box_center + 0.5 * o->extent;
    ++c.frames;
  }
  c.seen = true;
  c.outer.min = min_sum / c.frames;
  c.outer.max = max_sum / c.frames;
  if (table && std::abs((*table)[2]) > 1e-9) {
    const Vector3 middle = 0.5 * (c.outer.min + c.outer.max);
    c.table_z = -((*table)[0] * middle.x() + (*table)[1] * middle.y() + (*table)[3]) / (*table)[2];
  }
  return c;
}

SearchRegion region_from_vision(const VisionContainer& container, const pb::OccludedSearchExperiment& e) {
  const double inset = e.wall_thickness() + e.wall_margin();
  SearchRegion r;
  r.min = Vector3(container.outer.min.x() + inset, container.outer.min.y() + inset,
                  container.table_z + (e.floor_known() ? e.floor_thickness() : 0.0));
  r.max = Vector3(container.outer.max.x() - inset, container.outer.max.y() - inset, container.outer.max.z());
  if ((r.max - r.min).minCoeff() <= 0.0) {
    char text[200];
    std::snprintf(text, sizeof text, "the container vision saw (%.3f x %.3f x %.3f m) leaves nothing inside its walls",
                  container.outer.max.x() - container.outer.min.x(), container.outer.max.y() - container.outer.min.y(),
                  container.outer.max.z() - container.table_z);
    throw LabError(text);
  }
  return r;
}

Vector3 extent_in_base(const Vector3& own, const Isometry3& X_BaseObject) {
  if (std::abs(own.x() - own.y()) <= 0.001) return own;
  const double c = std::abs(std::cos(yaw_of(X_BaseObject))), s = std::abs(std::sin(yaw_of(X_BaseObject)));
  return Vector3(c * own.x() + s * own.y(), s * own.x() + c * own.y(), own.z());
}

std::vector<TrueTarget> true_targets(const GroundTruth& truth, const pb::OccludedSearchExperiment& e) {
  std::vector<TrueTarget> targets;
  for (const auto& o : truth.objects) {
    if (o.id == e.container_id()) continue;
    TrueTarget t;
    t.id = o.id;
    t.label = o.type;
    t.X_BaseObject = o.X_BaseObject;
    t.centre = o.X_BaseObject * Vector3(0.0, 0.0, 0.5 * o.extent.z());
    t.extent = extent_in_base(o.extent, o.X_BaseObject);
    targets.push_back(t);
  }
  return targets;
}

void score_findings(const std::vector<TrueTarget>& targets, const std::vector<FoundObject>& reported,
                    const pb::OccludedSearchExperiment& e, pb::OccludedSearchRecord* record) {
  struct Pair {
    double distance;
    size_t target, report;
  };
  std::vector<Pair> pairs;
  for (size_t t = 0; t < targets.size(); ++t) {
    for (size_t r = 0; r < reported.size(); ++r) {
      const double d = (reported[r].centre - targets[t].centre).norm();
      if (d <= e.association_distance()) pairs.push_back({d, t, r});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.distance < b.distance; });
  std::vector<int> report_of(targets.size(), -1), target_of(reported.size(), -1);
  for (const auto& p : pairs) {
    if (report_of[p.target] >= 0 || target_of[p.report] >= 0) continue;
    report_of[p.target] = static_cast<int>(p.report);
    target_of[p.report] = static_cast<int>(p.target);
  }

  record->clear_targets();
  record->clear_findings();
  for (size_t t = 0; t < targets.size(); ++t) {
    const TrueTarget& truth = targets[t];
    pb::OccludedTarget& s = *record->add_targets();
    s.set_id(truth.id);
    s.set_label(truth.label);
    pb::to_proto(truth.centre, s.mutable_true_centre());
    pb::to_proto(truth.extent, s.mutable_true_extent());
    s.set_yaw_deg(yaw_of(truth.X_BaseObject) / kDeg);
    s.set_candidate(is_candidate(truth.label, e));
    s.set_finding(report_of[t]);
    if (report_of[t] < 0) continue;
    const FoundObject& found = reported[static_cast<size_t>(report_of[t])];
    const Vector3 error = found.centre - truth.centre;
    s.set_position_error_cm(100.0 * error.norm());
    s.set_position_error_xy_cm(100.0 * error.head<2>().norm());
    s.set_found(error.norm() <= e.found_distance());
    s.set_extent_error_cm(100.0 * (found.extent - truth.extent).cwiseAbs().maxCoeff());
    s.set_reported_label(found.label);
    s.set_label_correct(found.label == truth.label);
  }
  uint32_t false_detections = 0;
  for (size_t r = 0; r < reported.size(); ++r) {
    const FoundObject& found = reported[r];
    pb::OccludedFinding& f = *record->add_findings();
    f.set_label(found.label);
    f.set_confidence(found.confidence);
    pb::to_proto(found.centre, f.mutable_centre());
    pb::to_proto(found.extent, f.mutable_extent());
    f.set_top(found.top);
    f.set_point_count(static_cast<uint32_t>(found.points.size()));
    if (target_of[r] >= 0) {
      f.set_matched_id(targets[static_cast<size_t>(target_of[r])].id);
    } else {
      f.set_false_detection(true);
      ++false_detections;
    }
  }
  record->set_false_detections(false_detections);
}

std::vector<pb::OccludedDescent> descents_of(const BehaviourReply& reply) {
  std::vector<pb::OccludedDescent> descents;
  for (size_t i = 0;; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "descent_%03zu", i);
    const auto point = reply.points.find(name);
    if (point == reply.points.end()) break;
    pb::OccludedDescent d;
    d.set_x(point->second.x());
    d.set_y(point->second.y());
    d.set_z(point->second.z());
    d.set_kind(static_cast<uint32_t>(std::lround(value_or(reply, std::string(name) + "_kind", 0.0))));
    descents.push_back(d);
  }
  return descents;
}

namespace {

// One try, filling `record` as it goes (so a try that fails keeps what it had learnt, e.g. the
// true objects, which then count as not found).
void search_once(Lab& lab, const pb::OccludedSearchExperiment& e, const pb::SceneCalibrationExperiment& poses,
                 const pb::OccludedScene& scene, uint32_t seed, uint32_t index, uint32_t count,
                 const std::string& report_dir, pb::OccludedSearchRecord* record) {
  const auto progress = [&](const std::string& phase, const std::string& message) {
    lab.progress({kExperiment, phase, scene.scene() + ": " + message, seed, index, count, 0, false});
  };
  record->Clear();
  record->set_scene(scene.scene());
  record->set_seed(seed);
  if (poses.reset_simulation()) lab.reset_scene(seed, scene.scene());
  const auto start = std::chrono::steady_clock::now();

  // 0. The wrist tag to the camera: the region is seen through this moment's extrinsics (a
  //    fresh system, or a restarted tag service, has none; perception then reports in the
  //    camera's frame).
  StampNs extrinsics_from = 0;
  if (scene.region_source() != pb::OccludedScene::CONFIG) {
    progress("extrinsics", "the wrist tag to the camera");
    const StampNs at_tag = lab.move_arm(pb::to_eigen(poses.tag_pose_position()), poses.tag_pose_yaw());
    extrinsics_from = lab.settled_extrinsics(at_tag, poses.extrinsics_frames()).second;
  }

  // 1. The arm out of the camera's view; the truth of this moment scores the search.
  const StampNs at_home = lab.move_arm(pb::to_eigen(poses.home_position()), poses.home_yaw());
  const GroundTruth before = lab.ground_truth(at_home);
  const std::vector<TrueTarget> targets = true_targets(before, e);
  score_findings(targets, {}, e, record);  // every object not found until the search says otherwise
  const TrueContainer container = true_container(before, e);
  if (container.known) {
    pb::to_proto(container.inner.min, record->mutable_true_inner_min());
    pb::to_proto(container.inner.max, record->mutable_true_inner_max());
    record->set_true_floor_z(container.inner.min.z());
    record->set_container_yaw_deg(container.yaw / kDeg);
  }

  // 2. The region.
  SearchRegion region;
  record->set_floor_known(e.floor_known());
  if (scene.region_source() == pb::OccludedScene::CONFIG) {
    record->set_region_source("config");
    region.min = pb::to_eigen(scene.region_min());
    region.max = pb::to_eigen(scene.region_max());
    if ((region.max - region.min).minCoeff() <= 0.0)
      throw LabError("the config's region for " + scene.scene() + " is empty (region_max not above region_min)");
  } else {
    record->set_region_source("vision");
    progress("vision", "the container from up to " + std::to_string(e.vision_frames()) + " frames");
    std::optional<TablePlane> table;
    const VisionContainer seen =
        vision_container(lab.vision(at_home, extrinsics_from, e.vision_frames(), &table), table, e);
    record->set_vision_frames(seen.frames);
    if (!seen.seen) throw LabError("vision did not see the container");
    region = region_from_vision(seen, e);
  }
  pb::to_proto(region.min, record->mutable_region_min());
  pb::to_proto(region.max, record->mutable_region_max());
  if (container.known) {
    // Against where the region would be from the true container (its inner box, in by the
    // margin): the error of vision, or of the config, not the margin itself.
    const Vector3 margin(e.wall_margin(), e.wall_margin(), 0.0);
    const Vector3 low = (region.min - (container.inner.min + margin)).cwiseAbs();
    const Vector3 high = (region.max - (container.inner.max - margin)).cwiseAbs();
    record->set_region_error_cm(100.0 * std::max({low.x(), low.y(), high.x(), high.y(), high.z()}));
  }

  // 3. The search.
  BehaviourCall call;
  call.behaviour = kBehaviour;
  call.region_min = region.min;
  call.region_max = region.max;
  call.estimate = 0.5 * (region.min + region.max);
  call.timeout_s = e.search_timeout_s();
  call.parameters["floor_known"] = e.floor_known() ? 1.0 : 0.0;
  if (e.spacing() > 0) call.parameters["spacing"] = e.spacing();
  if (e.max_descents() > 0) call.parameters["max_descents"] = e.max_descents();
  progress("search",
           "search_region over " +
               std::to_string(static_cast<int>(std::lround(100 * (region.max.x() - region.min.x())))) + " x " +
               std::to_string(static_cast<int>(std::lround(100 * (region.max.y() - region.min.y())))) + " cm");
  const BehaviourReply reply = lab.run_behaviour(call);
  record->set_message(reply.message);
  if (reply.status != BehaviourReply::Status::kSucceeded)
    throw LabError(std::string(kBehaviour) + " did not complete (" + status_name(reply.status) + "): " + reply.message);

  // 4. Scoring, against the truth before the search; and what the search moved.
  const std::vector<pb::OccludedDescent> descents = descents_of(reply);
  for (const auto& d : descents) *record->add_descent_points() = d;
  record->set_descents(static_cast<uint32_t>(std::lround(value_or(reply, "descents", descents.size()))));
  record->set_false_bottoms(static_cast<uint32_t>(std::lround(value_or(reply, "false_bottoms", 0))));
  record->set_inner_detections(static_cast<uint32_t>(std::lround(value_or(reply, "inner_detections", 0))));
  record->set_bottom_z(value_or(reply, "bottom_z", 0.0));
  record->set_scan_points(static_cast<uint32_t>(reply.scan.size()));
  score_findings(targets, reply.objects, e, record);

  const GroundTruth after = lab.ground_truth(0);
  record->set_collisions(after.collisions > before.collisions ? after.collisions - before.collisions : 0);
  const auto moved = [&](const std::string& id) {
    for (const auto& b : before.objects) {
      if (b.id != id) continue;
      for (const auto& a : after.objects) {
        if (a.id != id) continue;
        const double shift = (a.X_BaseObject.translation() - b.X_BaseObject.translation()).norm();
        const double turn = std::abs(std::remainder(yaw_of(a.X_BaseObject) - yaw_of(b.X_BaseObject), 2 * M_PI));
        return a.disturbed || shift > e.disturbed_distance() || turn > e.disturbed_angle_deg() * kDeg;
      }
      return true;  // gone from the scene
    }
    return false;
  };
  uint32_t disturbed = 0;
  for (auto& t : *record->mutable_targets()) {
    t.set_disturbed(moved(t.id()));
    disturbed += t.disturbed() ? 1 : 0;
  }
  if (container.known && moved(e.container_id())) ++disturbed;
  record->set_objects_disturbed(disturbed);
  record->set_wall_time_s(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());

  if (e.draw_searches()) {
    const std::string path =
        report_dir + "/occluded_search/" + file_stem(scene.scene()) + "_seed" + std::to_string(seed) + ".png";
    try {
      std::vector<Vector3> finger_points;
      for (const auto& s : reply.scan) finger_points.push_back(s.p_Base);
      for (const auto& o : reply.objects) finger_points.insert(finger_points.end(), o.points.begin(), o.points.end());
      make_dirs(report_dir + "/occluded_search");
      draw_occluded_search(*record, finger_points, path);
      record->set_png(path);
    } catch (const std::runtime_error& error) {
      PF_LOG(Error) << "cannot draw the search: " << error.what();  // the search counts all the same
    }
  }
  uint32_t found = 0;
  for (const auto& t : record->targets()) found += t.found() ? 1 : 0;
  progress("search_done", "found " + std::to_string(found) + " of " + std::to_string(record->targets_size()) + ", " +
                              std::to_string(record->false_detections()) + " false, " +
                              std::to_string(record->descents()) + " descents");
}

}  // namespace

pb::OccludedSearchRecord run_occluded_search_once(Lab& lab, const pb::OccludedSearchExperiment& e,
                                                  const pb::SceneCalibrationExperiment& poses,
                                                  const pb::OccludedScene& scene, uint32_t seed, uint32_t index,
                                                  uint32_t count, const std::string& report_dir) {
  pb::OccludedSearchRecord record;
  search_once(lab, e, poses, scene, seed, index, count, report_dir, &record);
  return record;
}

pb::OccludedSearchReport run_occluded_search(Lab& lab, const pb::OccludedSearchExperiment& e,
                                             const pb::SceneCalibrationExperiment& calibration,
                                             const DurableStore& store, const std::string& report_dir) {
  struct Search {
    const pb::OccludedScene* scene;
    uint32_t seed;
  };
  std::vector<Search> searches;
  for (const auto& scene : e.scenes()) {
    if (scene.seeds().empty()) searches.push_back({&scene, 1});
    for (uint32_t seed : scene.seeds()) searches.push_back({&scene, seed});
  }
  const auto count = static_cast<uint32_t>(searches.size());

  const std::string fingerprint = fingerprint_of(e, calibration);
  pb::OccludedSearchState state;
  load_progress(
      store, &state, [&] { return state.config_fingerprint() == fingerprint; }, "the occluded search");
  state.set_config_fingerprint(fingerprint);
  const auto save = [&] { save_progress(store, state, "the occluded search"); };
  const auto finished = [&](const std::string& scene, uint32_t seed) {
    for (const auto& r : state.finished()) {
      if (r.scene() == scene && r.seed() == seed) return true;
    }
    return false;
  };
  std::set<std::pair<std::string, uint32_t>> carried_over;  // finished by an earlier process
  for (const auto& r : state.finished()) carried_over.insert({r.scene(), r.seed()});

  // Calibrate on the cubes once (unless done before a restart): the searches share the robot.
  if (e.calibrate_first() && !state.has_calibration() && count > 0) {
    *state.mutable_calibration() =
        calibrate_before(lab, calibration, e.calibration_scene(), e.calibration_seed(), 0, 1, "the occluded search");
    save();
  }

  for (uint32_t i = 0; i < count; ++i) {
    const pb::OccludedScene& scene = *searches[i].scene;
    const uint32_t seed = searches[i].seed;
    if (finished(scene.scene(), seed)) {
      lab.progress({kExperiment, "skipped", scene.scene() + ": finished before a restart", seed, i, count, 0, false});
      continue;
    }
    const bool resumed =
        state.has_current_seed() && state.current_scene() == scene.scene() && state.current_seed() == seed;
    uint32_t attempts = resumed ? state.current_attempts() : 0;
    std::string failure = resumed ? state.current_failure() : "";
    pb::OccludedSearchRecord record;
    while (true) {
      if (attempts >= calibration.seed_attempts()) {
        // The last try's record keeps what it had learnt (its true objects count as not found).
        record.set_scene(scene.scene());
        record.set_seed(seed);
        record.set_failure(failure.empty() ? "no try of this search finished (the coordinator stopped during each)"
                                           : failure);
        break;
      }
      state.set_current_scene(scene.scene());
      state.set_current_seed(seed);
      state.set_current_attempts(++attempts);
      save();
      try {
        search_once(lab, e, calibration, scene, seed, i, count, report_dir, &record);
        break;
      } catch (const LabError& error) {
        failure = error.what();
        state.set_current_failure(failure);
        save();
        PF_LOG(Error) << scene.scene() << " seed " << seed << " try " << attempts << " of "
                      << calibration.seed_attempts() << " failed: " << failure;
        lab.progress({kExperiment, "retry", scene.scene() + ": " + failure, seed, i, count, 0, false});
      }
    }
    record.set_attempts(attempts);
    if (!record.failure().empty()) {
      lab.progress(
          {kExperiment, "search_done", scene.scene() + ": FAILED: " + record.failure(), seed, i, count, 0, false});
    }
    *state.add_finished() = record;
    state.clear_current_scene();
    state.clear_current_seed();
    state.clear_current_attempts();
    state.clear_current_failure();
    save();
  }

  pb::OccludedSearchReport report;
  report.set_experiment(kExperiment);
  report.set_found_distance_cm(100.0 * e.found_distance());
  for (const auto& r : state.finished()) {
    pb::OccludedSearchRecord& reported = *report.add_records() = r;
    if (carried_over.count({r.scene(), r.seed()})) reported.set_carried_over(true);
  }
  if (state.has_calibration()) *report.mutable_calibration() = state.calibration();
  summarize(&report);
  return report;
}

void summarize(pb::OccludedSearchReport* report) {
  report->clear_rows();
  std::vector<std::string> scenes = {""};  // "" stands for all
  for (const auto& r : report->records()) {
    if (std::find(scenes.begin(), scenes.end(), r.scene()) == scenes.end()) scenes.push_back(r.scene());
  }
  uint32_t failed_all = 0;
  for (const auto& scene : scenes) {
    pb::OccludedSearchRow& row = *report->add_rows();
    row.set_scene(scene.empty() ? "all" : scene);
    uint32_t searches = 0, failed = 0, objects = 0, found = 0, false_detections = 0, disturbed = 0, collisions = 0,
             candidates = 0, recognised = 0, false_bottoms = 0, descents = 0;
    std::vector<double> position_errors, extent_errors, times;
    for (const auto& r : report->records()) {
      if (!scene.empty() && r.scene() != scene) continue;
      ++searches;
      objects += static_cast<uint32_t>(r.targets_size());
      false_detections += r.false_detections();
      disturbed += r.objects_disturbed();
      collisions += r.collisions();
      if (!r.failure().empty()) {
        ++failed;
        continue;
      }
      for (const auto& t : r.targets()) {
        found += t.found() ? 1 : 0;
        if (t.finding() >= 0) {
          position_errors.push_back(t.position_error_cm());
          extent_errors.push_back(t.extent_error_cm());
        }
        if (t.found() && t.candidate()) {
          ++candidates;
          recognised += t.label_correct() ? 1 : 0;
        }
      }
      false_bottoms += r.false_bottoms();
      descents += r.descents();
      times.push_back(r.wall_time_s());
    }
    const auto mean = [](const std::vector<double>& v) {
      double sum = 0;
      for (double x : v) sum += x;
      return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
    };
    row.set_searches(searches);
    row.set_failed_searches(failed);
    row.set_objects(objects);
    row.set_found(found);
    row.set_found_percent(objects ? 100.0 * found / objects : 0.0);
    row.set_matched(static_cast<uint32_t>(position_errors.size()));
    row.set_position_error_mean_cm(mean(position_errors));
    if (!position_errors.empty()) {
      std::sort(position_errors.begin(), position_errors.end());
      const size_t n = position_errors.size();
      row.set_position_error_median_cm(n % 2 ? position_errors[n / 2]
                                             : 0.5 * (position_errors[n / 2 - 1] + position_errors[n / 2]));
    }
    row.set_extent_error_mean_cm(mean(extent_errors));
    row.set_false_detections(false_detections);
    row.set_objects_disturbed(disturbed);
    row.set_collisions(collisions);
    row.set_recognition_candidates(candidates);
    row.set_recognised(recognised);
    row.set_recognition_percent(candidates ? 100.0 * recognised / candidates : 0.0);
    const uint32_t completed = searches - failed;
    row.set_descents_mean(completed ? static_cast<double>(descents) / completed : 0.0);
    row.set_false_bottoms(false_bottoms);
    row.set_search_time_mean_s(mean(times));
    if (scene.empty()) failed_all = failed;
  }
  report->set_searches(static_cast<uint32_t>(report->records_size()));
  report->set_failed_searches(failed_all);
}

}  // namespace proxfusion::coordinator
