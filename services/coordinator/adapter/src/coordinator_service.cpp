#include "proxfusion/coordinator/coordinator_service.h"

#include <google/protobuf/text_format.h>
#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "proxfusion/common/log.h"
#include "proxfusion/coordinator/cube_selection.h"
#include "proxfusion/coordinator/scene_calibration_report.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/robot/gripper_model.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::coordinator {

namespace ids = proxfusion_msgs::msg;
using Clock = std::chrono::steady_clock;

namespace {

struct Stop {};  // the service is shutting down

Vector3 to_vec(const pb::Vec3& v) { return {v.x(), v.y(), v.z()}; }

void make_dirs(const std::string& path) {
  std::string partial;
  for (size_t i = 0; i <= path.size(); ++i) {
    if ((i == path.size() || path[i] == '/') && !partial.empty()) mkdir(partial.c_str(), 0755);
    if (i < path.size()) partial.push_back(path[i]);
  }
}

std::string env_or(const char* name, const std::string& fallback) {
  const char* value = std::getenv(name);
  return value && *value ? value : fallback;
}

bool is_cube_label(const std::string& label, const pb::SceneCalibrationExperiment& e) {
  if (e.cube_labels().empty()) return label == "cube";
  return std::find(e.cube_labels().begin(), e.cube_labels().end(), label) != e.cube_labels().end();
}

}  // namespace

// Everything the experiment waits on, filled by the executor thread, read by the worker.
struct Board {
  std::mutex mutex;
  std::condition_variable changed;
  std::optional<ids::SimGroundTruth> truth;
  std::optional<ids::ArmState> arm;
  std::optional<geometry_msgs::msg::TransformStamped> raw, corrected;
  std::optional<ids::CalibrationStatus> calibration_status;
  std::optional<ids::TablePlane> table;
  std::vector<std::pair<StampNs, ids::ExtrinsicsQuality>> qualities;  // recent
  std::vector<ids::DetectedObjectArray> objects;                      // recent
  std::map<std::string, ids::CalibrationResult> calibration_results;
  std::map<std::string, ids::ExplorationResult> exploration_results;
  // The last heartbeat of each service instance: who is alive, and since when.
  struct Incarnation {
    int32_t pid = 0;
    double uptime = 0.0;  // s
  };
  std::map<std::string, Incarnation> peers;
  std::set<std::string> exploration_heard;  // goal ids the exploration service gave feedback on
  bool stopping = false;
};

struct CoordinatorService::Impl {
  ServiceContext& context;
  pb::CoordinatorConfig config;
  Board board;
  std::thread worker;

  Publisher<ids::SimCommand> sim_pub;
  Publisher<ids::ArmCommand> arm_pub;
  Publisher<ids::CalibrationGoal> calibration_pub;
  Publisher<ids::ExplorationGoal> exploration_pub;
  Publisher<ids::ExplorationCancel> cancel_pub;
  Publisher<ids::ExperimentProgress> progress_pub;
  std::vector<Subscription> subs;
  uint64_t command_counter = static_cast<uint64_t>(wall_now_ns());
  uint32_t goal_counter = 0;

  Impl(ServiceContext& ctx, const pb::CoordinatorConfig& cfg) : context(ctx), config(cfg) {}
  ~Impl() {
    {
      std::lock_guard<std::mutex> lock(board.mutex);
      board.stopping = true;
    }
    board.changed.notify_all();
    if (worker.joinable()) worker.join();
  }

  // Waits until `ready()` (under the board's lock) or throws std::runtime_error(`what`).
  template <class Ready>
  void wait(double timeout_s, const std::string& what, Ready ready) {
    std::unique_lock<std::mutex> lock(board.mutex);
    const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (!ready()) {
      if (board.stopping) throw Stop{};
      if (board.changed.wait_until(lock, deadline) == std::cv_status::timeout && !ready()) {
        throw std::runtime_error("timed out after " + std::to_string(static_cast<int>(timeout_s)) + " s waiting for " +
                                 what);
      }
    }
  }
  template <class Ready>
  bool wait_quietly(double timeout_s, Ready ready) {
    try {
      wait(timeout_s, "", ready);
      return true;
    } catch (const std::runtime_error&) {
      return false;
    }
  }

  void progress(const std::string& phase, uint32_t seed, uint32_t index, uint32_t count, uint32_t step,
                const std::string& message, bool finished = false) {
    ids::ExperimentProgress p;
    p.header(msgs::make_header(wall_now_ns(), ""));
    p.experiment("scene_calibration");
    p.phase(phase);
    p.seed(seed);
    p.seed_index(index);
    p.seed_count(count);
    p.step(step);
    p.message(message);
    p.finished(finished);
    progress_pub.publish(p);
    PF_LOG(Info) << "[seed " << seed << " " << index + 1 << "/" << count << "] " << phase
                 << (message.empty() ? "" : ": ") << message;
  }

  // A sample written before the peer's reader is matched never reaches it (volatile QoS): wait
  // for the match (the peer being up) first.
  template <class T>
  void publish_to(const Publisher<T>& publisher, const T& sample, const std::string& peer) {
    wait(60.0, peer + " to be listening (is it running?)", [&] { return publisher.matched_subscribers() > 0; });
    publisher.publish(sample);
  }

  // ---------------------------------------------------------------------------- robot steps
  StampNs move_arm(const Vector3& position, double yaw) {
    ids::ArmCommand command;
    const uint64_t id = ++command_counter;
    command.command_id(id);
    command.target_tool_pose(msgs::to_pose(robot::tool_pose_pointing_down(position, yaw)));
    command.max_linear_speed(0.25);
    publish_to(arm_pub, command, "the arm driver");
    StampNs done = 0;
    wait(config.scene_calibration().motion_timeout_s(), "the arm (is robot_sim or the robot driver running?)", [&] {
      if (!board.arm || board.arm->last_command_id() != id || board.arm->active_command_id() == id) return false;
      done = msgs::to_stamp(board.arm->header().stamp());
      return true;
    });
    uint8_t result;
    {
      std::lock_guard<std::mutex> lock(board.mutex);
      result = board.arm->last_result();
    }
    if (result != ids::ArmState_Constants::RESULT_SUCCEEDED) {
      throw std::runtime_error("the arm did not reach (" + std::to_string(position.x()) + ", " +
                               std::to_string(position.y()) + ", " + std::to_string(position.z()) + "): result " +
                               std::to_string(result));
    }
    return done;
  }

  ids::CalibrationResult calibrate(ids::CalibrationGoal goal) {
    const auto& e = config.scene_calibration();
    for (uint32_t attempt = 0; attempt <= e.goal_retries() + 1; ++attempt) {
      goal.goal_id("coordinator-cal-" + std::to_string(++goal_counter));
      publish_to(calibration_pub, goal, "the calibration service");
      const std::string id = goal.goal_id();
      if (wait_quietly(e.goal_timeout_s() / 4, [&] { return board.calibration_results.count(id) > 0; })) {
        std::lock_guard<std::mutex> lock(board.mutex);
        return board.calibration_results[id];
      }
      context.diagnostics.count("calibration/retried");
      PF_LOG(Warn) << "no answer from calibration to goal " << id << "; retrying";
    }
    throw std::runtime_error("the calibration service does not answer (is it running?)");
  }

  bool board_has_result(const std::string& id) {
    std::lock_guard<std::mutex> lock(board.mutex);
    return board.exploration_results.count(id) > 0;
  }

  std::optional<ids::ExplorationResult> find_centroid(const Vector3& estimate, double size) {
    const auto& e = config.scene_calibration();
    for (uint32_t attempt = 0; attempt <= e.goal_retries(); ++attempt) {
      ids::ExplorationGoal goal;
      goal.goal_id("coordinator-find-" + std::to_string(++goal_counter));
      goal.behavior(ids::ExplorationGoal_Constants::FIND_OBJECT_CENTROID);
      goal.estimate(msgs::to_point(estimate));
      goal.object_size(size);
      goal.timeout(e.goal_timeout_s());
      const std::string id = goal.goal_id();
      publish_to(exploration_pub, goal, "the exploration service");
      const std::string& peer = e.exploration_instance();
      std::optional<Board::Incarnation> at_send;
      {
        std::lock_guard<std::mutex> lock(board.mutex);
        if (auto it = board.peers.find(peer); it != board.peers.end()) at_send = it->second;
      }
      // A new pid, or an uptime below the one at send time: the instance that had the goal is gone.
      // (Called under the board's lock. With no heartbeat before the send, the first one after it
      // is the instance that has the goal.)
      const auto restarted = [&] {
        auto it = board.peers.find(peer);
        if (it == board.peers.end()) return false;
        if (!at_send) at_send = it->second;
        return it->second.pid != at_send->pid || it->second.uptime + 1.0 < at_send->uptime;
      };
      // Sent again every 2 s until the service gives word of it: a goal written while the
      // service's reader is not matched yet (just restarted) or is about to be dropped (died, its
      // lease not expired) is lost. The service ignores a repeat of the goal it runs.
      bool lost = false;
      const auto heard = [&] {
        return board.exploration_heard.count(id) > 0 || board.exploration_results.count(id) > 0;
      };
      for (int resend = 0; resend < 15 && !wait_quietly(2.0, [&] { return heard() || (lost = restarted()); });
           ++resend) {
        exploration_pub.publish(goal);
      }
      if (!lost) {
        wait_quietly(e.goal_timeout_s() + 10.0, [&] {
          lost = restarted();
          return lost || board.exploration_results.count(id) > 0;
        });
      }
      if (lost) {
        context.diagnostics.count("exploration/restarted_during_goal");
        PF_LOG(Warn) << peer << " restarted while it had goal " << id << "; sending it again";
        continue;
      }
      if (!board_has_result(id)) {
        // A silent peer (crashed, restarted): cancel in case it is still at it, and retry.
        ids::ExplorationCancel cancel;
        cancel.goal_id(id);
        cancel_pub.publish(cancel);
        context.diagnostics.count("exploration/silent");
        PF_LOG(Warn) << "no result for " << id << " within " << e.goal_timeout_s() + 10.0 << " s; retrying";
        continue;
      }
      ids::ExplorationResult result;
      {
        std::lock_guard<std::mutex> lock(board.mutex);
        result = board.exploration_results[id];
      }
      if (result.status() == ids::GoalStatus_Constants::SUCCEEDED) return result;
      if (result.status() == ids::GoalStatus_Constants::REJECTED) {
        // Busy, most likely with a goal an earlier life of this coordinator sent: give it time to
        // end (it is bounded by its own timeout), then retry.
        PF_LOG(Warn) << "goal " << id << " rejected: " << result.message() << "; retrying in 5 s";
        wait_quietly(5.0, [] { return false; });
        continue;
      }
      PF_LOG(Warn) << "find_object_centroid " << id << " ended with status " << static_cast<int>(result.status())
                   << ": " << result.message();
      if (result.status() == ids::GoalStatus_Constants::FAILED)
        return std::nullopt;  // retrying a failed search repeats it
    }
    return std::nullopt;
  }

  // ---------------------------------------------------------------------------- one seed
  pb::SeedRun run_seed(uint32_t seed, uint32_t index, uint32_t count) {
    const auto& e = config.scene_calibration();
    const auto start = Clock::now();
    pb::SeedRun run;
    run.set_seed(seed);

    if (e.reset_simulation()) {
      progress("reset", seed, index, count, 0, "");
      uint32_t previous_trial = 0;
      {
        std::lock_guard<std::mutex> lock(board.mutex);
        if (board.truth) previous_trial = board.truth->trial();
      }
      ids::SimCommand reset;
      reset.command_id(++command_counter);
      reset.command(ids::SimCommand_Constants::RESET_SCENE);
      reset.seed(seed);
      publish_to(sim_pub, reset, "the simulator");
      wait(30.0, "the simulator to reset the scene (is robot_sim running?)",
           [&] { return board.truth && board.truth->seed() == seed && board.truth->trial() > previous_trial; });
    } else {
      wait(30.0, "ground truth", [&] { return board.truth.has_value(); });
    }

    ids::CalibrationGoal clear;
    clear.command(ids::CalibrationGoal_Constants::CLEAR);
    calibrate(clear);

    progress("extrinsics", seed, index, count, 0, "showing the wrist tag to the camera");
    const StampNs at_tag_pose = move_arm(to_vec(e.tag_pose_position()), e.tag_pose_yaw());
    // Settled when the AR-tag service has averaged enough frames taken after the arm arrived.
    wait(e.extrinsics_timeout_s(), "AR-tag extrinsics from frames at the tag pose (is artag_extrinsics running?)", [&] {
      uint32_t after = 0;
      for (const auto& [stamp, quality] : board.qualities) after += stamp >= at_tag_pose ? 1 : 0;
      return after >= e.extrinsics_frames() && board.raw && msgs::to_stamp(board.raw->header().stamp()) >= at_tag_pose;
    });
    StampNs raw_stamp;
    Isometry3 X_raw;
    {
      std::lock_guard<std::mutex> lock(board.mutex);
      raw_stamp = msgs::to_stamp(board.raw->header().stamp());
      X_raw = msgs::to_eigen(board.raw->transform());
    }
    // The calibration applies its (now empty) correction to these raw extrinsics and republishes.
    wait(20.0, "the calibration service to publish corrected extrinsics",
         [&] { return board.corrected && msgs::to_stamp(board.corrected->header().stamp()) >= raw_stamp; });

    progress("vision", seed, index, count, 0, "arm out of view; measuring the cubes");
    const StampNs at_home = move_arm(to_vec(e.home_position()), e.home_yaw());
    std::vector<ids::DetectedObjectArray> frames;
    wait(e.vision_timeout_s(), "object lists from perception taken after the arm left (is perception running?)", [&] {
      frames.clear();
      for (const auto& f : board.objects) {
        if (msgs::to_stamp(f.header().stamp()) >= at_home && msgs::to_stamp(f.extrinsics_stamp()) >= raw_stamp)
          frames.push_back(f);
      }
      return frames.size() >= e.vision_frames();
    });
    // Average each track's camera-frame centroid over the frames.
    std::optional<ids::TablePlane> table;
    {
      std::lock_guard<std::mutex> lock(board.mutex);
      table = board.table;
    }
    // A track counts as a cube when its latest frame carries a cube label (perception labels a
    // couple of objects a frame and its tracker carries labels on); its centroid is averaged over
    // every frame it appears in.
    std::map<uint32_t, std::pair<Vector3, int>> sums;
    std::map<uint32_t, bool> cube_now;
    for (const auto& f : frames) {
      for (const auto& o : f.objects()) {
        bool on_table = true;
        if (table) {
          const auto& c = table->coefficients();  // a x + b y + c z + d = 0 in base, unit normal up
          const Vector3 p = msgs::to_eigen(o.centroid());
          const double height = c[0] * p.x() + c[1] * p.y() + c[2] * p.z() + c[3];
          on_table = height > 0.0 && height < 3.0 * e.cube_size();
        }
        cube_now[o.track_id()] = is_cube_label(o.label(), e) && on_table;
        auto [slot, inserted] = sums.try_emplace(o.track_id(), Vector3::Zero(), 0);
        slot->second.first += msgs::to_eigen(o.centroid_camera());
        ++slot->second.second;
      }
    }
    std::vector<VisionCube> vision;
    for (const auto& [track, sum] : sums) {
      if (!cube_now[track]) continue;
      if (sum.second * 3 < static_cast<int>(frames.size())) continue;  // seen in too few frames
      VisionCube v;
      v.track_id = track;
      v.p_camera = sum.first / sum.second;
      vision.push_back(v);
    }
    std::vector<TruthCube> truth;
    {
      std::lock_guard<std::mutex> lock(board.mutex);
      for (const auto& o : board.truth->objects()) {
        if (o.type() == "cube") truth.push_back({o.id(), msgs::to_eigen(o.centroid())});
      }
    }
    match_to_truth(vision, truth, X_raw, e.match_distance());
    for (const auto& v : vision) {
      const Vector3 p = X_raw * v.p_camera;
      PF_LOG(Info) << "vision cube track " << v.track_id << " at (" << p.x() << ", " << p.y() << ", " << p.z() << ")"
                   << (v.truth_index >= 0 ? " = " + truth[static_cast<size_t>(v.truth_index)].id
                                          : std::string(" (no true cube near)"));
    }
    run.set_cubes_in_scene(static_cast<uint32_t>(truth.size()));
    run.set_cubes_seen_by_vision(static_cast<uint32_t>(vision.size()));
    const auto add_row = [&](uint32_t k, const std::string& update, const Isometry3& X) {
      const Offsets o = offsets(vision, truth, X);
      auto* row = run.add_rows();
      row->set_cubes_verified(k);
      row->set_update(update);
      row->set_mean_offset_cm(100.0 * o.mean);
      row->set_max_offset_cm(100.0 * o.max);
      progress(
          "measured", seed, index, count, k,
          std::to_string(o.count) + " cubes, mean offset " + std::to_string(100.0 * o.mean) + " cm (" + update + ")");
    };
    add_row(0, "none", X_raw);
    if (vision.empty()) throw std::runtime_error("vision found no cubes");

    // A random order drawn from the seed (the paper's), which the spread order starts from.
    std::vector<size_t> random_order(vision.size());
    for (size_t i = 0; i < random_order.size(); ++i) random_order[i] = i;
    std::shuffle(random_order.begin(), random_order.end(), std::mt19937(seed));
    const VerifyOrder verify_order =
        e.verify_order() == pb::SceneCalibrationExperiment::RANDOM ? VerifyOrder::kRandom : VerifyOrder::kSpread;
    std::vector<Vector3> estimates_raw;  // base frame through the raw extrinsics: good enough to spread
    for (const auto& v : vision) estimates_raw.push_back(X_raw * v.p_camera);
    std::vector<bool> search_failed(vision.size(), false);
    Isometry3 X_current = X_raw;
    uint32_t verified = 0;
    uint32_t status_revision = 0;
    {
      std::lock_guard<std::mutex> lock(board.mutex);
      if (board.calibration_status) status_revision = board.calibration_status->revision();
    }
    double touch_error_sum = 0;
    int touch_errors = 0;
    std::vector<bool> touched(vision.size(), false);
    while (verified < e.cubes_to_verify()) {
      const auto next = next_cube_to_verify(estimates_raw, touched, search_failed, random_order, verify_order);
      if (!next) break;  // every cube verified or failed
      const size_t candidate = *next;
      const VisionCube& v = vision[candidate];
      const Vector3 estimate = X_current * v.p_camera;
      progress("touch", seed, index, count, verified,
               "find_object_centroid near " + std::to_string(estimate.x()) + ", " + std::to_string(estimate.y()));
      const auto found = find_centroid(estimate, e.cube_size());
      if (!found) {
        run.set_searches_failed(run.searches_failed() + 1);
        search_failed[candidate] = true;
        continue;
      }
      const Vector3 touched_centroid = msgs::to_eigen(found->centroid());
      if (v.truth_index >= 0) {
        touch_error_sum += (touched_centroid - truth[static_cast<size_t>(v.truth_index)].centroid).norm();
        ++touch_errors;
      }
      ids::CalibrationGoal add;
      add.command(ids::CalibrationGoal_Constants::ADD_PAIRS);
      ids::CentroidPair pair;
      pair.object_id("track_" + std::to_string(v.track_id));
      pair.vision_centroid_camera(msgs::to_point(v.p_camera));
      pair.touch_centroid_base(found->centroid());
      add.pairs().push_back(pair);
      const ids::CalibrationResult result = calibrate(add);
      if (result.status() != ids::GoalStatus_Constants::SUCCEEDED) {
        throw std::runtime_error("calibration refused a pair: " + result.message());
      }
      ++verified;
      touched[candidate] = true;
      // The corrected extrinsics as the calibration service publishes them (its correction applied
      // to the raw extrinsics it holds, which the AR-tag service may have refined meanwhile).
      wait(20.0, "the calibration status with " + std::to_string(verified) + " pairs", [&] {
        return board.calibration_status && board.calibration_status->pair_count() == verified &&
               board.calibration_status->revision() > status_revision;
      });
      {
        std::lock_guard<std::mutex> lock(board.mutex);
        X_current = msgs::to_eigen(board.calibration_status->corrected_extrinsics().transform());
        status_revision = board.calibration_status->revision();
      }
      static const char* names[] = {"none", "translation", "averaged translation", "rigid transformation"};
      add_row(verified, names[std::min<int>(result.update(), 3)], X_current);
    }
    // The arm back out of the way, ready for the next trial; then the ground truth of that moment.
    const StampNs back_home = move_arm(to_vec(e.home_position()), e.home_yaw());
    wait(10.0, "ground truth after the last motion",
         [&] { return board.truth && msgs::to_stamp(board.truth->header().stamp()) >= back_home; });
    {
      std::lock_guard<std::mutex> lock(board.mutex);
      uint32_t disturbed = 0;
      for (const auto& o : board.truth->objects()) disturbed += o.disturbed() ? 1 : 0;
      run.set_objects_disturbed(disturbed);
      run.set_collisions(board.truth->collisions());
    }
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
    }
    if (touch_errors) run.set_touch_error_mm_mean(1000.0 * touch_error_sum / touch_errors);
    run.set_wall_time_s(std::chrono::duration<double>(Clock::now() - start).count());
    return run;
  }

  // ---------------------------------------------------------------------------- the experiment
  void run_experiment() {
    const auto& e = config.scene_calibration();
    std::vector<uint32_t> seeds(e.seeds().begin(), e.seeds().end());
    if (seeds.empty()) seeds = {1, 2, 3, 4, 5};
    const std::string state_dir = env_or("PROXFUSION_STATE_DIR", config.state_dir());
    const std::string report_dir = env_or("PROXFUSION_REPORT_DIR", config.report_dir());
    const std::string state_path = state_dir + "/experiment.state.textproto";
    std::string fingerprint;
    google::protobuf::TextFormat::PrintToString(e, &fingerprint);
    pb::ExperimentState state;
    {
      std::ifstream in(state_path);
      std::ostringstream text;
      text << in.rdbuf();
      if (!text.str().empty() && (!google::protobuf::TextFormat::ParseFromString(text.str(), &state) ||
                                  state.config_fingerprint() != fingerprint)) {
        state.Clear();  // another experiment's progress (or unreadable): start over
      }
    }
    state.set_experiment("scene_calibration");
    state.set_config_fingerprint(fingerprint);
    const auto save_state = [&] {
      make_dirs(state_dir);
      std::string text;
      google::protobuf::TextFormat::PrintToString(state, &text);
      const std::string tmp = state_path + ".tmp";
      std::ofstream(tmp) << text;
      std::rename(tmp.c_str(), state_path.c_str());
    };
    for (size_t i = 0; i < seeds.size(); ++i) {
      bool done = false;
      for (const auto& r : state.finished()) done = done || r.seed() == seeds[i];
      if (done) {
        progress("skipped", seeds[i], static_cast<uint32_t>(i), static_cast<uint32_t>(seeds.size()), 0,
                 "finished before a restart");
        continue;
      }
      pb::SeedRun run;
      try {
        run = run_seed(seeds[i], static_cast<uint32_t>(i), static_cast<uint32_t>(seeds.size()));
      } catch (const std::runtime_error& error) {
        // The seed's rows so far are kept; the reason is in the report.
        run.set_seed(seeds[i]);
        run.set_failure(error.what());
        context.diagnostics.count("seeds/failed");
        PF_LOG(Error) << "seed " << seeds[i] << " stopped: " << error.what();
      }
      *state.add_finished() = run;
      save_state();
    }
    // The report.
    pb::SceneCalibrationReport report;
    report.set_experiment("scene_calibration");
    std::vector<pb::SeedRun> runs(state.finished().begin(), state.finished().end());
    std::vector<double> times;
    uint32_t disturbed = 0, collisions = 0;
    for (const auto& run : runs) {
      report.add_seeds(run.seed());
      *report.add_runs() = run;
      disturbed += run.objects_disturbed();
      collisions = std::max(collisions, run.collisions());
      if (run.wall_time_s() > 0) times.push_back(run.wall_time_s());
    }
    for (const auto& row : aggregate_rows(runs)) *report.add_rows() = row;
    for (double v : paper_table1()) report.add_paper_offsets_cm(v);
    report.set_objects_disturbed(disturbed);
    report.set_collisions(collisions);
    {
      std::lock_guard<std::mutex> lock(board.mutex);
      if (board.truth) report.set_scene(board.truth->scene());
    }
    if (!times.empty()) {
      std::sort(times.begin(), times.end());
      report.set_wall_time_per_seed_s_median(times[times.size() / 2]);
    }
    make_dirs(report_dir);
    try {
      write_json(report, report_dir + "/table1.json");
      for (const auto& run : runs) {
        if (run.cubes_size() == 0) continue;
        draw_offsets(run, false, report_dir + "/fig5_before_calibration.png");
        draw_offsets(run, true, report_dir + "/fig5_after_calibration.png");
        break;
      }
    } catch (const std::exception& error) {
      PF_LOG(Error) << "cannot write the report: " << error.what();
      context.diagnostics.count("report/write_failed");
    }
    std::cout << "\n"
              << format_table(report) << "  report: " << report_dir << "/table1.json, " << report_dir
              << "/fig5_before_calibration.png, " << report_dir << "/fig5_after_calibration.png\n"
              << std::flush;
    progress("finished", 0, static_cast<uint32_t>(seeds.size()), static_cast<uint32_t>(seeds.size()), 0,
             "report in " + report_dir, true);
    // The experiment is over; the next run starts from scratch.
    std::remove(state_path.c_str());
  }
};

CoordinatorService::CoordinatorService(ServiceContext& context, const pb::CoordinatorConfig& config)
    : impl_(std::make_unique<Impl>(context, config)) {
  Impl& s = *impl_;
  Board& b = s.board;
  const auto& t = config.topics();
  s.sim_pub = context.node.advertise<ids::SimCommand>(t.sim_command(), qos::kCommand);
  s.arm_pub = context.node.advertise<ids::ArmCommand>(t.arm_command(), qos::kCommand);
  s.calibration_pub = context.node.advertise<ids::CalibrationGoal>(t.calibration_goal(), qos::kCommand);
  s.exploration_pub = context.node.advertise<ids::ExplorationGoal>(t.exploration_goal(), qos::kCommand);
  s.cancel_pub = context.node.advertise<ids::ExplorationCancel>(t.exploration_cancel(), qos::kCommand);
  s.progress_pub = context.node.advertise<ids::ExperimentProgress>(t.progress(), qos::kLatched);
  const auto store = [&b](auto&& update) {
    {
      std::lock_guard<std::mutex> lock(b.mutex);
      update();
    }
    b.changed.notify_all();
  };
  s.subs.push_back(context.node.subscribe<ids::SimGroundTruth>(
      t.ground_truth(), qos::kLatched, [store, &b](const ids::SimGroundTruth& m) { store([&] { b.truth = m; }); }));
  s.subs.push_back(context.node.subscribe<ids::ArmState>(
      t.arm_state(), qos::kState, [store, &b](const ids::ArmState& m) { store([&] { b.arm = m; }); },
      SubscribeOptions{1024}));
  s.subs.push_back(context.node.subscribe<geometry_msgs::msg::TransformStamped>(
      t.raw_extrinsics(), qos::kLatched,
      [store, &b](const geometry_msgs::msg::TransformStamped& m) { store([&] { b.raw = m; }); }));
  s.subs.push_back(context.node.subscribe<geometry_msgs::msg::TransformStamped>(
      t.corrected_extrinsics(), qos::kLatched,
      [store, &b](const geometry_msgs::msg::TransformStamped& m) { store([&] { b.corrected = m; }); }));
  s.subs.push_back(context.node.subscribe<ids::ExtrinsicsQuality>(
      t.raw_extrinsics_quality(), qos::kLatched, [store, &b](const ids::ExtrinsicsQuality& m) {
        store([&] {
          b.qualities.emplace_back(msgs::to_stamp(m.header().stamp()), m);
          if (b.qualities.size() > 200) b.qualities.erase(b.qualities.begin());
        });
      }));
  s.subs.push_back(context.node.subscribe<ids::DetectedObjectArray>(t.objects(), qos::kState,
                                                                    [store, &b](const ids::DetectedObjectArray& m) {
                                                                      store([&] {
                                                                        b.objects.push_back(m);
                                                                        if (b.objects.size() > 60)
                                                                          b.objects.erase(b.objects.begin());
                                                                      });
                                                                    }));
  s.subs.push_back(context.node.subscribe<ids::TablePlane>(
      t.table(), qos::kLatched, [store, &b](const ids::TablePlane& m) { store([&] { b.table = m; }); }));
  s.subs.push_back(context.node.subscribe<ids::CalibrationStatus>(
      t.calibration_status(), qos::kLatched,
      [store, &b](const ids::CalibrationStatus& m) { store([&] { b.calibration_status = m; }); }));
  s.subs.push_back(context.node.subscribe<ids::CalibrationResult>(
      t.calibration_result(), qos::kCommand,
      [store, &b](const ids::CalibrationResult& m) { store([&] { b.calibration_results[m.goal_id()] = m; }); }));
  s.subs.push_back(context.node.subscribe<ids::ServiceDiagnostics>(
      t.diagnostics(), qos::kLatched,
      [store, &b](const ids::ServiceDiagnostics& m) { store([&] {
                                                        b.peers[m.instance()] = {m.pid(), m.uptime()};
                                                      }); },
      SubscribeOptions{256}));
  s.subs.push_back(context.node.subscribe<ids::ExplorationFeedback>(
      t.exploration_feedback(), qos::kCommand,
      [store, &b](const ids::ExplorationFeedback& m) { store([&] { b.exploration_heard.insert(m.goal_id()); }); },
      SubscribeOptions{256}));
  s.subs.push_back(context.node.subscribe<ids::ExplorationResult>(
      t.exploration_result(), qos::kCommand,
      [store, &b](const ids::ExplorationResult& m) { store([&] { b.exploration_results[m.goal_id()] = m; }); }));

  s.worker = std::thread([&s, &context] {
    try {
      s.run_experiment();
      if (s.config.exit_when_done()) context.executor.stop();
    } catch (const Stop&) {
      // shutting down
    } catch (const std::exception& error) {
      PF_LOG(Error) << "experiment failed: " << error.what();
      context.diagnostics.set_health(Health::kError, error.what());
    }
  });
}

CoordinatorService::~CoordinatorService() = default;

}  // namespace proxfusion::coordinator
