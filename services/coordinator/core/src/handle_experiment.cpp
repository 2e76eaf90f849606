#include "proxfusion/coordinator/handle_experiment.h"

#include <google/protobuf/text_format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <random>

#include "progress.h"
#include "proxfusion/common/filesystem.h"
#include "proxfusion/common/log.h"
#include "proxfusion/common/proto_geometry.h"
#include "proxfusion/coordinator/handle_report.h"
#include "proxfusion/coordinator/scene_calibration.h"

namespace proxfusion::coordinator {

namespace {

constexpr const char* kExperiment = "handle_search";
constexpr double kDeg = M_PI / 180.0;

bool is_cup_label(const std::string& label, const pb::HandleSearchExperiment& e) {
  if (e.cup_labels().empty()) return label == "025_mug";
  return std::find(e.cup_labels().begin(), e.cup_labels().end(), label) != e.cup_labels().end();
}

double yaw_of(const Isometry3& X) { return std::atan2(X.linear()(1, 0), X.linear()(0, 0)); }

std::string fingerprint_of(const pb::HandleSearchExperiment& e, const pb::SceneCalibrationExperiment& c) {
  std::string a, b;
  google::protobuf::TextFormat::PrintToString(e, &a);
  google::protobuf::TextFormat::PrintToString(c, &b);
  return a + "\n--\n" + b;
}

bool unfinished(BehaviourReply::Status s) {
  return s == BehaviourReply::Status::kTimedOut || s == BehaviourReply::Status::kNoAnswer ||
         s == BehaviourReply::Status::kCancelled;
}

}  // namespace

double angle_difference(double a, double b) {
  double d = std::fmod(a - b, 2.0 * M_PI);
  if (d <= -M_PI) d += 2.0 * M_PI;
  if (d > M_PI) d -= 2.0 * M_PI;
  return d;
}

std::optional<TrueHandle> true_handle(const GroundTruth& truth) {
  for (const auto& o : truth.objects) {
    if (!o.has_handle) continue;
    TrueHandle h;
    h.object_id = o.id;
    h.axis = o.X_BaseObject.translation();
    h.center = o.handle_center;
    h.bearing = std::atan2(h.center.y() - h.axis.y(), h.center.x() - h.axis.x());
    h.yaw = yaw_of(o.X_BaseObject);
    h.pixels_visible = o.handle_pixels_visible;
    return h;
  }
  return std::nullopt;
}

VisionHandle vision_handle(const std::vector<VisionFrame>& frames, const pb::HandleSearchExperiment& e) {
  // The cup: the track with a cup label in the most frames (perception's tracker keeps a track's
  // id and label across frames).
  std::map<uint32_t, int> seen;
  for (const auto& f : frames) {
    for (const auto& o : f.objects) {
      if (is_cup_label(o.label, e)) ++seen[o.track_id];
    }
  }
  VisionHandle v;
  if (seen.empty()) return v;
  const uint32_t cup = std::max_element(seen.begin(), seen.end(), [](const auto& a, const auto& b) {
                         return a.second < b.second;
                       })->first;
  Vector3 centroid_sum = Vector3::Zero(), handle_sum = Vector3::Zero(), origin_sum = Vector3::Zero();
  double cos_sum = 0, sin_sum = 0;
  for (const auto& f : frames) {
    for (const auto& o : f.objects) {
      if (o.track_id != cup) continue;
      ++v.frames_with_cup;
      centroid_sum += o.p_Base;
      origin_sum += o.model_origin;
      if (o.handle_visible) {
        ++v.frames_with_handle;
        handle_sum += o.handle_position;
        cos_sum += std::cos(o.handle_angle);
        sin_sum += std::sin(o.handle_angle);
      }
    }
  }
  v.cup_seen = v.frames_with_cup > 0;
  v.centroid = centroid_sum / std::max<uint32_t>(1, v.frames_with_cup);
  v.axis = origin_sum / std::max<uint32_t>(1, v.frames_with_cup);
  v.axis.z() = v.centroid.z();
  v.handle = v.frames_with_handle > 0;
  if (v.handle) {
    v.point = handle_sum / v.frames_with_handle;
    v.bearing = std::atan2(sin_sum, cos_sum);  // the circular mean
  }
  return v;
}

pb::HandleEstimate score_handle(bool claimed, const Vector3& point, double bearing, const TrueHandle& truth,
                                const pb::HandleSearchExperiment& e) {
  pb::HandleEstimate s;
  s.set_claimed(claimed);
  if (!claimed) {
    s.set_found(false);
    return s;
  }
  const double bearing_error = std::abs(angle_difference(bearing, truth.bearing)) / kDeg;
  const double point_error = (point - truth.center).norm();
  const double point_error_xy = (point - truth.center).head<2>().norm();
  s.set_bearing_deg(bearing / kDeg);
  s.set_bearing_error_deg(bearing_error);
  s.set_point_error_cm(100.0 * point_error);
  s.set_point_error_xy_cm(100.0 * point_error_xy);
  s.set_x(point.x());
  s.set_y(point.y());
  s.set_z(point.z());
  // Judged in the table plane: where the handle is round the cup. The fingers measure it at
  // their sensors' height, about 1.6 cm below its centre, which a 3D distance would count
  // against them although they found it.
  s.set_found(bearing_error <= e.bearing_tolerance_deg() && point_error_xy <= e.point_tolerance());
  return s;
}

double turn_for(uint32_t seed, uint32_t trial, const pb::HandleSearchExperiment& e) {
  std::mt19937_64 rng((static_cast<uint64_t>(seed) << 32) ^ (0x9e3779b97f4a7c15ull + trial));
  const double lo = std::min(e.turn_min_deg(), e.turn_max_deg()), hi = std::max(e.turn_min_deg(), e.turn_max_deg());
  const double magnitude = std::uniform_real_distribution<double>(lo, hi)(rng);
  const bool negative = std::bernoulli_distribution(0.5)(rng);
  return (negative ? -magnitude : magnitude) * kDeg;
}

pb::HandleTrial run_handle_trial(Lab& lab, const pb::HandleSearchExperiment& e,
                                 const pb::SceneCalibrationExperiment& poses, uint32_t seed, uint32_t trial,
                                 uint32_t trial_index, uint32_t trial_count) {
  const auto start = std::chrono::steady_clock::now();
  const auto progress = [&](const std::string& phase, const std::string& message) {
    lab.progress({kExperiment, phase, message, seed, trial_index, trial_count, trial, false});
  };
  pb::HandleTrial t;
  t.set_seed(seed);
  t.set_trial(trial);

  // 1. Vision, with the arm out of view. The truth of this moment judges it.
  const StampNs at_home = lab.move_arm(pb::to_eigen(poses.home_position()), poses.home_yaw());
  const GroundTruth truth = lab.ground_truth(at_home);
  const auto handle = true_handle(truth);
  if (!handle) throw LabError("the scene has no object with a handle (is robot_sim on the mug scene?)");
  t.set_true_bearing_deg(handle->bearing / kDeg);
  t.set_true_handle_x(handle->center.x());
  t.set_true_handle_y(handle->center.y());
  t.set_true_handle_z(handle->center.z());
  t.set_handle_pixels_visible(handle->pixels_visible);
  t.set_handle_in_view(handle->pixels_visible >= e.in_view_pixels());
  progress("vision", "the cup from up to " + std::to_string(e.vision_frames()) + " frames");
  std::optional<TablePlane> table;
  const std::vector<VisionFrame> frames = lab.vision(at_home, 0, e.vision_frames(), &table);
  const VisionHandle vision = vision_handle(frames, e);
  t.set_vision_frames(vision.frames_with_cup);
  t.set_vision_frames_with_handle(vision.frames_with_handle);
  if (!vision.cup_seen) throw LabError("vision did not see the cup in " + std::to_string(frames.size()) + " frames");
  *t.mutable_vision() = score_handle(vision.handle, vision.point, vision.bearing, *handle, e);

  // 2. Algorithm 2 from vision's axis of the cup, on every trial.
  t.set_vision_axis_error_cm(100.0 * (vision.axis - handle->axis).head<2>().norm());
  t.set_vision_centroid_error_cm(100.0 * (vision.centroid - handle->axis).head<2>().norm());
  progress("find_handle", "from vision's axis of the cup");
  BehaviourCall find;
  find.behaviour = "find_handle";
  find.estimate = vision.axis;
  find.object_size = e.cup_height();
  find.timeout_s = e.find_handle_timeout_s();
  const BehaviourReply found = lab.run_behaviour(find);
  if (unfinished(found.status)) throw LabError("find_handle did not finish: " + found.message);
  const bool claimed = found.status == BehaviourReply::Status::kSucceeded && found.points.count("handle") &&
                       found.values.count("bearing");
  *t.mutable_proximity() = score_handle(claimed, claimed ? found.points.at("handle") : Vector3::Zero(),
                                        claimed ? found.values.at("bearing") : 0.0, *handle, e);
  if (!claimed) t.mutable_proximity()->set_message(found.message);
  // Disturbed by this scan: the cup moved while the fingers turned round it. (The simulator's own
  // flag counts from where the cup was last set down, so it would carry an earlier scan's push.)
  const GroundTruth after_scan = lab.ground_truth(0);
  for (const auto& o : after_scan.objects) {
    if (o.id != handle->object_id) continue;
    if ((o.X_BaseObject.translation() - handle->axis).norm() > 0.001 ||
        std::abs(angle_difference(yaw_of(o.X_BaseObject), handle->yaw)) > 0.01)
      t.set_disturbed(true);
  }

  // 3. The rows that combine them.
  t.set_both_found(t.vision().found() || t.proximity().found());
  const bool agree =
      t.vision().claimed() && t.proximity().claimed() &&
      std::abs(angle_difference(vision.bearing, found.values.count("bearing") ? found.values.at("bearing") : 0.0)) <=
          e.bearing_tolerance_deg() * kDeg;
  t.set_vision_verified_found(t.vision().found() && agree);

  // 4. Turn the cup for the next trial, by the handle the fingers found.
  if (e.grasp_and_turn() && claimed && found.points.count("axis")) {
    const double turn = turn_for(seed, trial, e);
    t.set_grasp_attempted(true);
    t.set_turn_requested_deg(turn / kDeg);
    progress("grasp", "turning the cup by " + std::to_string(static_cast<int>(std::lround(turn / kDeg))) + " deg");
    BehaviourCall grasp;
    grasp.behaviour = "grasp_and_turn";
    grasp.estimate = found.points.at("handle");
    grasp.parameters["axis_x"] = found.points.at("axis").x();
    grasp.parameters["axis_y"] = found.points.at("axis").y();
    grasp.parameters["turn"] = turn;
    grasp.timeout_s = e.grasp_timeout_s();
    const BehaviourReply turned = lab.run_behaviour(grasp);
    if (unfinished(turned.status)) throw LabError("grasp_and_turn did not finish: " + turned.message);
    const auto grasped = turned.values.find("grasped");
    t.set_grasp_succeeded(turned.status == BehaviourReply::Status::kSucceeded && grasped != turned.values.end() &&
                          grasped->second > 0.5);
    if (!t.grasp_succeeded()) {
      PF_LOG(Warn) << "seed " << seed << " trial " << trial << ": grasp failed: " << turned.message;
    }
    const GroundTruth after_turn = lab.ground_truth(0);
    if (const auto now = true_handle(after_turn))
      t.set_turn_measured_deg(angle_difference(now->yaw, handle->yaw) / kDeg);
  }
  t.set_wall_time_s(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  progress("trial", std::string("vision ") + (t.vision().found() ? "found" : "missed") + ", proximity " +
                        (t.proximity().found() ? "found" : "missed") + ", grasp " +
                        (!t.grasp_attempted()  ? "not tried"
                         : t.grasp_succeeded() ? "held"
                                               : "failed"));
  return t;
}

pb::MergedCloudFigures run_merged_cloud(Lab& lab, const pb::HandleSearchExperiment& e,
                                        const pb::SceneCalibrationExperiment& poses, uint32_t seed,
                                        const std::string& report_dir) {
  pb::MergedCloudFigures figures;
  figures.set_seed(seed);
  try {
    const StampNs at_home = lab.move_arm(pb::to_eigen(poses.home_position()), poses.home_yaw());
    const GroundTruth truth = lab.ground_truth(at_home);
    const auto handle = true_handle(truth);
    if (!handle) throw LabError("the scene has no object with a handle");
    std::optional<TablePlane> table;
    const VisionHandle vision = vision_handle(lab.vision(at_home, 0, e.vision_frames(), &table), e);
    if (!vision.cup_seen) throw LabError("vision did not see the cup");
    const std::vector<Vector3> camera = lab.camera_points(at_home);
    const auto [X_raw, X_corrected] = lab.latest_extrinsics();

    BehaviourCall scan;
    scan.behaviour = "scan_object";
    scan.estimate = vision.axis;
    scan.object_size = e.cup_height();
    scan.timeout_s = e.scan_timeout_s();
    lab.progress({kExperiment, "scan", "the 360 degree scan for the merged cloud", seed, 0, 1, 0, false});
    const BehaviourReply scanned = lab.run_behaviour(scan);
    if (scanned.status != BehaviourReply::Status::kSucceeded)
      throw LabError("scan_object did not complete: " + scanned.message);

    // The true mesh where the cup stands (evaluation only).
    CupGeometry cup;
    cup.mesh_path = expand_shared_data(e.cup_mesh());
    cup.X_BaseCup = Isometry3::Identity();
    for (const auto& o : truth.objects) {
      if (o.id == handle->object_id) cup.X_BaseCup = o.X_BaseObject;
    }
    cup.body_radius = e.cup_body_radius();
    cup.height = e.cup_height();
    // The camera's points of the cup: near the axis vision sees, above the table (through the
    // corrected extrinsics and their camera scale, the system's best; the same points are
    // measured through both).
    const Vector3 axis(vision.centroid.x(), vision.centroid.y(), 0.0);
    const double table_z = table ? -(*table)[3] / std::max(1e-9, (*table)[2]) : 0.0;
    std::vector<Vector3> cup_points_camera;
    for (const auto& p : camera) {
      const Vector3 b = X_corrected * p;
      if ((b - axis).head<2>().norm() > e.crop_radius()) continue;
      if (b.z() < table_z + 0.004 || b.z() > table_z + e.cup_height() + 0.02) continue;
      cup_points_camera.push_back(p);
    }
    MergedCloud cloud;
    for (const auto& p : cup_points_camera) cloud.camera.push_back(X_corrected * p);
    for (const auto& s : scanned.scan) (s.finger == 0 ? cloud.left : cloud.right).push_back(s.p_Base);
    std::vector<Vector3> camera_raw;
    for (const auto& p : cup_points_camera) camera_raw.push_back(X_raw * p);
    figures = measure_merged_cloud(cloud, camera_raw, cup);
    figures.set_seed(seed);
    make_dirs(report_dir);
    figures.set_pcd(report_dir + "/merged_cloud.pcd");
    figures.set_png(report_dir + "/merged_cloud.png");
    write_merged_cloud_pcd(cloud, figures.pcd());
    draw_merged_cloud(cloud, cup, figures.png());
  } catch (const LabError& error) {
    figures.set_failure(error.what());
  } catch (const std::runtime_error& error) {
    // A mesh that cannot be read or a report that cannot be written: the trials go on.
    figures.set_failure(error.what());
  }
  if (!figures.failure().empty()) {
    PF_LOG(Error) << "merged cloud: " << figures.failure();
  }
  return figures;
}

pb::HandleSearchReport run_handle_search(Lab& lab, const pb::HandleSearchExperiment& e,
                                         const pb::SceneCalibrationExperiment& calibration, const DurableStore& store,
                                         const std::string& report_dir) {
  // Seed 1 when none is given (push_back, not `= {1}`: GCC 12 warns falsely of a bad free there).
  std::vector<uint32_t> seeds(e.seeds().begin(), e.seeds().end());
  if (seeds.empty()) seeds.push_back(1);
  const std::string fingerprint = fingerprint_of(e, calibration);
  pb::HandleSearchState state;
  load_progress(
      store, &state, [&] { return state.config_fingerprint() == fingerprint; }, "the handle search");
  state.set_config_fingerprint(fingerprint);
  const auto save = [&] { save_progress(store, state, "the handle search"); };
  const uint32_t per_seed = e.trials_per_seed();
  const auto total = static_cast<uint32_t>(seeds.size() * per_seed);
  for (size_t s = 0; s < seeds.size(); ++s) {
    const uint32_t seed = seeds[s];
    uint32_t done = 0;
    for (const auto& t : state.finished()) done += t.seed() == seed ? 1 : 0;
    if (done >= per_seed) continue;

    // Set the seed's scene up: calibrate on the cubes (unless done before a restart), then the mug.
    bool calibrated = false;
    for (const auto& c : state.calibrations()) calibrated = calibrated || c.seed() == seed;
    if (e.calibrate_first() && !calibrated) {
      *state.add_calibrations() =
          calibrate_before(lab, calibration, e.calibration_scene(), seed, static_cast<uint32_t>(s),
                           static_cast<uint32_t>(seeds.size()), "seed " + std::to_string(seed));
      save();
    }
    if (calibration.reset_simulation()) {
      // A new seed, or a restart in the middle of one: the scene is set up from the seed (so a
      // cup a killed coordinator left in the gripper is back on the table).
      lab.reset_scene(seed, e.scene());
    }
    state.set_current_seed(seed);
    save();

    if (e.merged_cloud() && s == 0 && !state.has_merged_cloud()) {
      *state.mutable_merged_cloud() = run_merged_cloud(lab, e, calibration, seed, report_dir);
      save();
    }

    for (uint32_t trial = done; trial < per_seed; ++trial) {
      const auto index = static_cast<uint32_t>(s * per_seed + trial);
      pb::HandleTrial record;
      for (uint32_t attempt = 1;; ++attempt) {
        try {
          record = run_handle_trial(lab, e, calibration, seed, trial, index, total);
          break;
        } catch (const LabError& error) {
          PF_LOG(Error) << "seed " << seed << " trial " << trial << " try " << attempt << " failed: " << error.what();
          if (attempt >= calibration.seed_attempts()) {
            record.Clear();
            record.set_seed(seed);
            record.set_trial(trial);
            record.set_failure(error.what());
            break;
          }
          lab.progress({kExperiment, "retry", error.what(), seed, index, total, trial, false});
          // The step that failed may have left the cup anywhere (in the gripper, pushed over) or
          // the simulator restarted on its own scene: set the seed's scene up again.
          if (calibration.reset_simulation()) lab.reset_scene(seed, e.scene());
        }
      }
      *state.add_finished() = record;
      save();
    }
    state.clear_current_seed();
    save();
  }

  pb::HandleSearchReport report;
  report.set_experiment(kExperiment);
  report.set_scene(e.scene());
  for (uint32_t seed : seeds) report.add_seeds(seed);
  for (const auto& t : state.finished()) *report.add_records() = t;
  for (const auto& c : state.calibrations()) *report.add_calibrations() = c;
  if (state.has_merged_cloud()) *report.mutable_merged_cloud() = state.merged_cloud();
  summarize(&report);
  return report;
}

void summarize(pb::HandleSearchReport* report) {
  report->clear_rows();
  report->clear_more_rows();
  const auto n = static_cast<uint32_t>(report->records_size());
  report->set_trials(n);
  uint32_t vision = 0, proximity = 0, both = 0, verified = 0, attempted = 0, held = 0, disturbed = 0, in_view = 0,
           failed = 0, vision_in_view = 0;
  std::vector<double> times;
  for (const auto& t : report->records()) {
    vision += t.vision().found() ? 1 : 0;
    proximity += t.proximity().found() ? 1 : 0;
    both += t.both_found() ? 1 : 0;
    verified += t.vision_verified_found() ? 1 : 0;
    attempted += t.grasp_attempted() ? 1 : 0;
    held += t.grasp_succeeded() ? 1 : 0;
    disturbed += t.disturbed() ? 1 : 0;
    in_view += t.handle_in_view() ? 1 : 0;
    vision_in_view += t.handle_in_view() && t.vision().found() ? 1 : 0;
    failed += !t.failure().empty() ? 1 : 0;
    if (t.failure().empty()) times.push_back(t.wall_time_s());
  }
  const auto add_row = [&](const std::string& name, uint32_t found, uint32_t trials, std::optional<double> paper) {
    auto* row = paper ? report->add_rows() : report->add_more_rows();
    row->set_sensor_data(name);
    row->set_found(found);
    row->set_trials(trials);
    row->set_found_percent(trials ? 100.0 * found / trials : 0.0);
    if (paper) row->set_paper_percent(*paper);
  };
  // The paper's Table II: 25 of 32 by RGB-D, 32 of 32 by proximity and by both (vision OR proximity).
  add_row("RGB-D", vision, n, 78.13);
  add_row("Proximity", proximity, n, 100.0);
  add_row("RGB-D and proximity", both, n, 100.0);
  add_row("RGB-D verified by proximity", verified, n, std::nullopt);
  add_row("RGB-D, handle in the camera's view", vision_in_view, in_view, std::nullopt);
  report->set_grasps_attempted(attempted);
  report->set_grasps_succeeded(held);
  report->set_grasp_success_percent(attempted ? 100.0 * held / attempted : 0.0);
  report->set_objects_disturbed(disturbed);
  report->set_handle_in_view_percent(n ? 100.0 * in_view / n : 0.0);
  report->set_failed_trials(failed);
  if (!times.empty()) {
    std::sort(times.begin(), times.end());
    report->set_trial_time_median_s(times[times.size() / 2]);
  }
}

}  // namespace proxfusion::coordinator
