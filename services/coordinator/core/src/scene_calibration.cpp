#include "proxfusion/coordinator/scene_calibration.h"

#include <google/protobuf/text_format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <optional>
#include <random>
#include <set>

#include "progress.h"
#include "proxfusion/common/log.h"
#include "proxfusion/common/proto_geometry.h"
#include "proxfusion/coordinator/cube_selection.h"

namespace proxfusion::coordinator {

namespace {

constexpr const char* kExperiment = "scene_calibration";

bool is_cube_label(const std::string& label, const pb::SceneCalibrationExperiment& e) {
  if (e.cube_labels().empty()) return label == "cube";
  return std::find(e.cube_labels().begin(), e.cube_labels().end(), label) != e.cube_labels().end();
}

std::string format_mm(const Vector3& p) {
  char text[64];
  std::snprintf(text, sizeof text, "(%.3f, %.3f, %.3f)", p.x(), p.y(), p.z());
  return text;
}

}  // namespace

const char* update_name(int update) {
  static const char* names[] = {"none", "translation", "averaged translation", "rigid transformation",
                                "rigid + camera scale"};
  return names[std::clamp(update, 0, 4)];
}

std::vector<VisionCube> select_cubes(const std::vector<VisionFrame>& frames, const std::optional<TablePlane>& table,
                                     const pb::SceneCalibrationExperiment& e) {
  // Perception labels a couple of objects a frame and its tracker carries labels on, so a track's
  // latest frame says whether it is a cube.
  std::map<uint32_t, std::pair<Vector3, int>> sums;
  std::map<uint32_t, bool> cube_now;
  std::map<uint32_t, std::pair<Vector3, int>> model_offsets;
  for (const auto& f : frames) {
    for (const auto& o : f.objects) {
      bool on_table = true;
      if (table) {
        const double height = table->head<3>().dot(o.p_Base) + (*table)[3];
        on_table = height > 0.0 && height < 3.0 * e.cube_size();
      }
      cube_now[o.track_id] = is_cube_label(o.label, e) && on_table;
      auto [slot, inserted] = sums.try_emplace(o.track_id, Vector3::Zero(), 0);
      slot->second.first += o.p_Camera;
      if (cube_now[o.track_id]) {
        // The recognised box model's origin is its bottom centre; its centre is half a cube up
        // its own axis, wherever the cube's visible sides pull the centroid.
        auto [offset, added] = model_offsets.try_emplace(o.track_id, Vector3::Zero(), 0);
        offset->second.first += o.model_origin + 0.5 * e.cube_size() * o.model_up - o.p_Base;
        ++offset->second.second;
      }
      ++slot->second.second;
    }
  }
  std::vector<VisionCube> cubes;
  for (const auto& [track, sum] : sums) {
    if (!cube_now[track]) continue;
    if (sum.second * 3 < static_cast<int>(frames.size())) continue;  // seen in too few frames
    VisionCube v;
    v.track_id = track;
    v.p_camera = sum.first / sum.second;
    if (const auto offset = model_offsets.find(track); offset != model_offsets.end() && offset->second.second > 0) {
      v.model_offset_base = offset->second.first / offset->second.second;
    }
    cubes.push_back(v);
  }
  return cubes;
}

pb::SeedRun run_scene_calibration_seed(Lab& lab, const pb::SceneCalibrationExperiment& e, uint32_t seed, uint32_t index,
                                       uint32_t count) {
  const auto start = std::chrono::steady_clock::now();
  const auto progress = [&](const std::string& phase, uint32_t step, const std::string& message) {
    lab.progress({kExperiment, phase, message, seed, index, count, step, false});
  };
  pb::SeedRun run;
  run.set_seed(seed);

  progress("reset", 0, "");
  GroundTruth truth_now = e.reset_simulation() ? lab.reset_scene(seed, e.scene()) : lab.ground_truth(0);
  lab.clear_calibration();

  progress("extrinsics", 0, "showing the wrist tag to the camera");
  const StampNs at_tag_pose = lab.move_arm(pb::to_eigen(e.tag_pose_position()), e.tag_pose_yaw());
  const auto [X_raw, raw_stamp] = lab.settled_extrinsics(at_tag_pose, e.extrinsics_frames());

  progress("vision", 0, "arm out of view; measuring the cubes");
  const StampNs at_home = lab.move_arm(pb::to_eigen(e.home_position()), e.home_yaw());
  std::optional<TablePlane> table;
  const std::vector<VisionFrame> frames = lab.vision(at_home, raw_stamp, e.vision_frames(), &table);
  std::vector<VisionCube> vision = select_cubes(frames, table, e);
  if (e.vision_centroid() == pb::SceneCalibrationExperiment::MODEL_CENTER) {
    // Perception placed the objects through the raw extrinsics (the calibration was cleared).
    for (auto& v : vision) v.p_camera += X_raw.linear().transpose() * v.model_offset_base;
  }

  // Ground truth judges, and only here: which vision object is which true cube.
  std::vector<TruthCube> truth;
  for (const auto& o : truth_now.objects) {
    if (o.type == "cube") truth.push_back({o.id, o.centroid, o.centroid_arm.value_or(o.centroid)});
  }
  match_to_truth(vision, truth, X_raw, e.match_distance());
  for (const auto& v : vision) {
    PF_LOG(Info) << "vision cube track " << v.track_id << " at " << format_mm(X_raw * v.p_camera)
                 << (v.truth_index >= 0 ? " = " + truth[static_cast<size_t>(v.truth_index)].id
                                        : std::string(" (no true cube near)"));
  }
  run.set_cubes_in_scene(static_cast<uint32_t>(truth.size()));
  run.set_cubes_seen_by_vision(static_cast<uint32_t>(vision.size()));
  const auto add_row = [&](uint32_t k, const std::string& update, const CameraToBase& X) {
    const Offsets o = offsets(vision, truth, X);
    const Offsets in_arm = offsets(vision, truth, X, TruthFrame::kArm);
    auto* row = run.add_rows();
    row->set_cubes_verified(k);
    row->set_update(update);
    row->set_mean_offset_cm(100.0 * o.mean);
    row->set_max_offset_cm(100.0 * o.max);
    row->set_mean_offset_arm_cm(100.0 * in_arm.mean);
    row->set_max_offset_arm_cm(100.0 * in_arm.max);
    progress(
        "measured", k,
        std::to_string(o.count) + " cubes, mean offset " + std::to_string(100.0 * o.mean) + " cm (" + update + ")");
  };
  add_row(0, "none", X_raw);
  if (vision.empty()) throw LabError("vision found no cubes");

  // A random order drawn from the seed (the paper's), which the spread order starts from.
  std::vector<size_t> random_order(vision.size());
  for (size_t i = 0; i < random_order.size(); ++i) random_order[i] = i;
  std::shuffle(random_order.begin(), random_order.end(), std::mt19937(seed));
  const VerifyOrder verify_order =
      e.verify_order() == pb::SceneCalibrationExperiment::RANDOM ? VerifyOrder::kRandom : VerifyOrder::kSpread;
  std::vector<Vector3> estimates_raw;  // base frame through the raw extrinsics: good enough to spread
  for (const auto& v : vision) estimates_raw.push_back(X_raw * v.p_camera);
  std::vector<bool> touched(vision.size(), false), search_failed(vision.size(), false);
  std::vector<Vector3> touched_centroids(vision.size(), Vector3::Zero());
  CameraToBase X_current = X_raw;
  uint32_t verified = 0;
  double touch_error_sum = 0, touch_error_arm_sum = 0;
  int touch_errors = 0;
  while (verified < e.cubes_to_verify()) {
    const auto next = next_cube_to_verify(estimates_raw, touched, search_failed, random_order, verify_order);
    if (!next) break;  // every cube verified or failed
    const VisionCube& v = vision[*next];
    BehaviourCall call;
    call.behaviour = "find_object_centroid";
    call.estimate = X_current * v.p_camera;
    call.object_size = e.cube_size();
    call.timeout_s = e.goal_timeout_s();
    if (e.finger_base_samples() > 0) {
      // The sensors' base values drift through a seed (temperature, ambient light), and a few
      // counts move a distance far down Equation 1's curve by millimetres. Measure them again,
      // the hand high over this cube (the search starts from here), where nothing is in range.
      progress("finger_base", verified, "measuring the finger sensors' base values");
      lab.move_arm(call.estimate + Vector3(0.0, 0.0, e.finger_base_tool_height()), 0.0);
      const FingerBaseResult base = lab.measure_finger_base(e.finger_base_samples(), e.finger_base_timeout_s());
      if (!base.ok) {
        // Not fatal: the search runs on the values in use; the report counts it.
        PF_LOG(Warn) << "finger base values not measured before the touch near " << format_mm(call.estimate) << ": "
                     << base.message;
        run.set_finger_base_failures(run.finger_base_failures() + 1);
      }
    }
    progress("touch", verified, "find_object_centroid near " + format_mm(call.estimate));
    const BehaviourReply found = lab.run_behaviour(call);
    if (found.status == BehaviourReply::Status::kTimedOut || found.status == BehaviourReply::Status::kNoAnswer ||
        found.status == BehaviourReply::Status::kCancelled) {
      // Not the cube's fault: the exploration service did not finish. The seed is tried again.
      throw LabError("find_object_centroid did not finish: " + found.message);
    }
    if (found.status != BehaviourReply::Status::kSucceeded || !found.points.count("centroid")) {
      // The fingers did not find this cube (Algorithm 1's timeout): the next cube is tried.
      PF_LOG(Warn) << "find_object_centroid near " << format_mm(call.estimate) << " failed: " << found.message;
      run.set_searches_failed(run.searches_failed() + 1);
      search_failed[*next] = true;
      continue;
    }
    Vector3 touched_centroid = found.points.at("centroid");
    if (e.touch_centroid() == pb::SceneCalibrationExperiment::PAPER_COM && found.contact_points.size() == 4) {
      // Algorithm 1, line 21: COM(P0-P3).
      touched_centroid = Vector3::Zero();
      for (const Vector3& p : found.contact_points) touched_centroid += 0.25 * p;
    }
    // A touch far from its estimate may have found a neighbour: with offsets beyond the search
    // radius (a 15 degree extrinsics error gives 5-7 cm) the search's retries can wander onto
    // the next cube, and pairing it with this vision cube would corrupt every later correction.
    // If another vision cube, through the extrinsics of this moment, is nearer the touch by more
    // than a cube's size, the touch is not paired and this cube counts as not found.
    const double to_target = (call.estimate - touched_centroid).norm();
    std::optional<size_t> nearer;
    double to_nearer = to_target - e.cube_size();
    for (size_t j = 0; j < vision.size(); ++j) {
      if (j == *next) continue;
      const double to_other = (X_current * vision[j].p_camera - touched_centroid).norm();
      if (to_other < to_nearer) {
        nearer = j;
        to_nearer = to_other;
      }
    }
    if (nearer) {
      PF_LOG(Warn) << "find_object_centroid near " << format_mm(call.estimate) << " touched a cube at "
                   << format_mm(touched_centroid) << ", nearer vision cube track " << vision[*nearer].track_id
                   << ": not paired";
      run.set_touches_rejected(run.touches_rejected() + 1);
      run.set_searches_failed(run.searches_failed() + 1);
      search_failed[*next] = true;
      continue;
    }
    if (v.truth_index >= 0) {
      const TruthCube& t = truth[static_cast<size_t>(v.truth_index)];
      touch_error_sum += (touched_centroid - t.centroid).norm();
      touch_error_arm_sum += (touched_centroid - t.centroid_arm).norm();
      ++touch_errors;
    }
    const CalibrationState state =
        lab.add_calibration_pair("track_" + std::to_string(v.track_id), v.p_camera, touched_centroid);
    ++verified;
    touched[*next] = true;
    touched_centroids[*next] = touched_centroid;
    // The corrected extrinsics as the calibration service published them.
    X_current = CameraToBase(state.X_BaseCamera_corrected, state.camera_xy_scale);
    add_row(verified, update_name(state.update), X_current);
  }
  // The arm back out of the way, ready for the next seed; then the truth of that moment.
  const StampNs back_home = lab.move_arm(pb::to_eigen(e.home_position()), e.home_yaw());
  const GroundTruth after = lab.ground_truth(back_home);
  uint32_t disturbed = 0;
  for (const auto& o : after.objects) disturbed += o.disturbed ? 1 : 0;
  run.set_camera_xy_scale(X_current.xy_scale);
  run.set_objects_disturbed(disturbed);
  run.set_collisions(after.collisions);
  for (size_t i = 0; i < vision.size(); ++i) {
    if (vision[i].truth_index < 0) continue;
    const auto& t = truth[static_cast<size_t>(vision[i].truth_index)];
    auto* c = run.add_cubes();
    c->set_id(t.id);
    c->set_true_x(t.centroid.x());
    c->set_true_y(t.centroid.y());
    c->set_true_z(t.centroid.z());
    const Vector3 raw = X_raw * vision[i].p_camera, corrected = X_current * vision[i].p_camera;
    c->set_raw_x(raw.x());
    c->set_raw_y(raw.y());
    c->set_raw_z(raw.z());
    c->set_corrected_x(corrected.x());
    c->set_corrected_y(corrected.y());
    c->set_corrected_z(corrected.z());
    c->set_touched(touched[i]);
    c->set_arm_x(t.centroid_arm.x());
    c->set_arm_y(t.centroid_arm.y());
    c->set_arm_z(t.centroid_arm.z());
    if (touched[i]) {
      c->set_touched_x(touched_centroids[i].x());
      c->set_touched_y(touched_centroids[i].y());
      c->set_touched_z(touched_centroids[i].z());
    }
  }
  if (touch_errors) {
    run.set_touch_error_mm_mean(1000.0 * touch_error_sum / touch_errors);
    run.set_touch_error_arm_mm_mean(1000.0 * touch_error_arm_sum / touch_errors);
  }
  double arm_error_sum = 0;
  for (const TruthCube& t : truth) arm_error_sum += (t.centroid_arm - t.centroid).norm();
  if (!truth.empty()) run.set_arm_error_mm(1000.0 * arm_error_sum / static_cast<double>(truth.size()));
  run.set_wall_time_s(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return run;
}

pb::SceneCalibrationReport run_scene_calibration(Lab& lab, const pb::SceneCalibrationExperiment& e,
                                                 const DurableStore& store) {
  std::vector<uint32_t> seeds(e.seeds().begin(), e.seeds().end());
  if (seeds.empty()) seeds = {1, 2, 3, 4, 5};
  const auto count = static_cast<uint32_t>(seeds.size());
  std::string fingerprint;
  google::protobuf::TextFormat::PrintToString(e, &fingerprint);
  pb::ExperimentState state;
  load_progress(
      store, &state, [&] { return state.experiment() == kExperiment && state.config_fingerprint() == fingerprint; },
      "the scene calibration");
  state.set_experiment(kExperiment);
  state.set_config_fingerprint(fingerprint);
  const auto save = [&] { save_progress(store, state, "the scene calibration"); };
  std::set<uint32_t> carried_over;  // seeds an earlier process finished
  for (uint32_t i = 0; i < count; ++i) {
    const uint32_t seed = seeds[i];
    bool done = false;
    for (const auto& r : state.finished()) done = done || r.seed() == seed;
    if (done) {
      carried_over.insert(seed);
      lab.progress({kExperiment, "skipped", "finished before a restart", seed, i, count, 0, false});
      continue;
    }
    const bool resumed = state.current_seed() == seed;
    uint32_t attempts = resumed ? state.current_attempts() : 0;
    pb::SeedRun run;
    std::string failure = resumed ? state.current_failure() : "";
    while (true) {
      if (attempts >= e.seed_attempts()) {
        run.Clear();
        run.set_seed(seed);
        run.set_failure(failure.empty() ? "no try of this seed finished (the coordinator stopped during each)"
                                        : failure);
        break;
      }
      state.set_current_seed(seed);
      state.set_current_attempts(++attempts);
      save();
      try {
        run = run_scene_calibration_seed(lab, e, seed, i, count);
        break;
      } catch (const LabError& error) {
        failure = error.what();
        state.set_current_failure(failure);
        save();
        PF_LOG(Error) << "seed " << seed << " try " << attempts << " of " << e.seed_attempts()
                      << " failed: " << failure;
        lab.progress({kExperiment, "retry", failure, seed, i, count, 0, false});
      }
    }
    run.set_attempts(attempts);
    {
      std::string summary = run.failure().empty() ? "" : "FAILED: " + run.failure();
      if (run.failure().empty() && run.rows_size() > 0) {
        char text[128];
        std::snprintf(text, sizeof text, "mean offset %.2f cm before, %.2f cm after %u cubes",
                      run.rows(0).mean_offset_cm(), run.rows(run.rows_size() - 1).mean_offset_cm(),
                      run.rows(run.rows_size() - 1).cubes_verified());
        summary = text;
      }
      lab.progress({kExperiment, "seed_done", summary, seed, i, count, 0, false});
    }
    *state.add_finished() = run;
    state.clear_current_seed();
    state.clear_current_attempts();
    state.clear_current_failure();
    save();
  }

  pb::SceneCalibrationReport report;
  report.set_experiment(kExperiment);
  std::vector<pb::SeedRun> completed;
  std::vector<double> times;
  uint32_t disturbed = 0, collisions = 0;
  for (const auto& run : state.finished()) {
    report.add_seeds(run.seed());
    pb::SeedRun& reported = *report.add_runs() = run;
    if (carried_over.count(run.seed()) != 0) reported.set_carried_over(true);
    if (run.has_failure()) {
      report.add_failed_seeds(run.seed());
      continue;
    }
    completed.push_back(run);
    disturbed += run.objects_disturbed();
    collisions = std::max(collisions, run.collisions());
    if (run.wall_time_s() > 0) times.push_back(run.wall_time_s());
  }
  report.set_seeds_completed(static_cast<uint32_t>(completed.size()));
  for (const auto& row : aggregate_rows(completed)) *report.add_rows() = row;
  for (double v : paper_table1()) report.add_paper_offsets_cm(v);
  report.set_objects_disturbed(disturbed);
  report.set_collisions(collisions);
  if (!times.empty()) {
    std::sort(times.begin(), times.end());
    report.set_wall_time_per_seed_s_median(times[times.size() / 2]);
  }
  return report;
}

pb::SeedCalibration calibrate_before(Lab& lab, const pb::SceneCalibrationExperiment& settings, const std::string& scene,
                                     uint32_t seed, uint32_t index, uint32_t count, const std::string& before_what) {
  pb::SceneCalibrationExperiment on_scene = settings;
  on_scene.set_scene(scene);
  pb::SeedCalibration c;
  c.set_seed(seed);
  for (uint32_t attempt = 1;; ++attempt) {
    try {
      const pb::SeedRun run = run_scene_calibration_seed(lab, on_scene, seed, index, count);
      c.set_offset_before_cm(run.rows(0).mean_offset_cm());
      c.set_offset_after_cm(run.rows(run.rows_size() - 1).mean_offset_cm());
      c.clear_failure();
      return c;
    } catch (const LabError& error) {
      c.set_failure(error.what());
      PF_LOG(Error) << "calibration before " << before_what << " failed (try " << attempt << "): " << error.what();
      if (attempt >= settings.seed_attempts()) return c;  // what follows runs on the raw extrinsics
    }
  }
}

}  // namespace proxfusion::coordinator
