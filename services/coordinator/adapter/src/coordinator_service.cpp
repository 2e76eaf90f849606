#include "proxfusion/coordinator/coordinator_service.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <deque>
#include <iostream>
#include <sstream>
#include <thread>

#include "proxfusion/common/condition.h"
#include "proxfusion/common/config.h"
#include "proxfusion/common/durable_store.h"
#include "proxfusion/common/filesystem.h"
#include "proxfusion/common/log.h"
#include "proxfusion/coordinator/handle_experiment.h"
#include "proxfusion/coordinator/handle_report.h"
#include "proxfusion/coordinator/lab.h"
#include "proxfusion/coordinator/occluded_report.h"
#include "proxfusion/coordinator/occluded_search.h"
#include "proxfusion/coordinator/scene_calibration.h"
#include "proxfusion/coordinator/scene_calibration_report.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/msgs/validate.h"
#include "proxfusion/robot/gripper_model.h"
#include "proxfusion/transport/goal_protocol.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::coordinator {

namespace ids = proxfusion_msgs::msg;

namespace {

using CalibrationClient =
    GoalClient<ids::CalibrationGoal, ids::CalibrationFeedback, ids::CalibrationResult, ids::CalibrationCancel>;
using ExplorationClient =
    GoalClient<ids::ExplorationGoal, ids::ExplorationFeedback, ids::ExplorationResult, ids::ExplorationCancel>;

GroundTruth to_truth(const ids::SimGroundTruth& m) {
  GroundTruth t;
  t.scene = m.scene();
  t.seed = m.seed();
  t.trial = m.trial();
  t.collisions = m.collisions();
  t.stamp = msgs::to_stamp(m.header().stamp());
  for (const auto& o : m.objects()) {
    GroundTruth::Object object{o.id(), o.type(), msgs::to_eigen(o.centroid()), o.disturbed()};
    object.X_BaseObject = msgs::to_eigen(o.pose());
    object.grasped = o.grasped();
    object.has_handle = o.has_handle();
    object.handle_center = msgs::to_eigen(o.handle_center());
    object.handle_pixels_visible = o.handle_pixels_visible();
    object.extent = msgs::to_eigen(o.extent());
    object.centroid_arm = msgs::to_eigen(o.centroid_arm());
    t.objects.push_back(object);
  }
  return t;
}

VisionFrame to_frame(const ids::DetectedObjectArray& m) {
  VisionFrame f;
  f.stamp = msgs::to_stamp(m.header().stamp());
  f.extrinsics_stamp = msgs::to_stamp(m.extrinsics_stamp());
  for (const auto& o : m.objects()) {
    VisionFrame::Object object{o.track_id(), o.label(), msgs::to_eigen(o.centroid()),
                               msgs::to_eigen(o.centroid_camera())};
    object.model_origin = msgs::to_eigen(o.pose().position());
    object.model_up = msgs::to_eigen(o.pose().orientation()).toRotationMatrix().col(2);
    object.box_center = msgs::to_eigen(o.box_center());
    object.extent = msgs::to_eigen(o.extent());
    object.handle_visible = o.handle_visible();
    object.handle_position = msgs::to_eigen(o.handle_position());
    object.handle_angle = o.handle_angle();
    f.objects.push_back(object);
  }
  return f;
}

BehaviourReply::Status to_reply_status(uint8_t status) {
  switch (status) {
    case goal_status::SUCCEEDED:
      return BehaviourReply::Status::kSucceeded;
    case goal_status::FAILED:
      return BehaviourReply::Status::kFailed;
    case goal_status::CANCELED:
      return BehaviourReply::Status::kCancelled;
    case goal_status::TIMED_OUT:
      return BehaviourReply::Status::kTimedOut;
    default:
      return BehaviourReply::Status::kRejected;
  }
}

// The camera scale a calibration status carries; 1 for 0 (a publisher that does not fill the
// field) and for anything not finite and positive.
double camera_scale_of(const ids::CalibrationStatus& status) {
  const double m = status.camera_xy_scale();
  return std::isfinite(m) && m > 0.0 ? m : 1.0;
}

}  // namespace

// The Lab over DDS. Subscriptions (executor thread) keep the latest state on the board; the
// experiment (worker thread) waits on it. Goals go through the shared goal protocol.
class DdsLab : public Lab {
 public:
  DdsLab(ServiceContext& context, const pb::CoordinatorConfig& config)
      : context_(context),
        points_topic_(config.topics().camera_points()),
        e_(config.scene_calibration()),
        calibration_(context.node,
                     GoalTopics{config.topics().calibration_goal(), config.topics().calibration_feedback(),
                                config.topics().calibration_result(), config.topics().calibration_cancel()},
                     client_options(config, e_.calibration_instance())),
        exploration_(context.node,
                     GoalTopics{config.topics().exploration_goal(), config.topics().exploration_feedback(),
                                config.topics().exploration_result(), config.topics().exploration_cancel()},
                     client_options(config, e_.exploration_instance())) {
    const auto& t = config.topics();
    auto& node = context.node;
    sim_pub_ = node.advertise<ids::SimCommand>(t.sim_command(), qos::kCommand);
    arm_pub_ = node.advertise<ids::ArmCommand>(t.arm_command(), qos::kCommand);
    progress_pub_ = node.advertise<ids::ExperimentProgress>(t.progress(), qos::kLatched);
    finger_base_pub_ = node.advertise<ids::FingerCalibrationRequest>(t.finger_calibration_request(), qos::kCommand);
    keep(node.subscribe<ids::FingerCalibrationReply>(t.finger_calibration_reply(), qos::kCommand,
                                                     [this](const ids::FingerCalibrationReply& m) {
                                                       board_.update([&] {
                                                         finger_base_replies_.push_back(m);
                                                         if (finger_base_replies_.size() > 16)
                                                           finger_base_replies_.pop_front();
                                                       });
                                                     }));
    keep(node.subscribe<ids::SimGroundTruth>(
        t.ground_truth(), qos::kLatched, [this](const ids::SimGroundTruth& m) { board_.update([&] { truth_ = m; }); }));
    keep(node.subscribe<ids::ArmState>(
        t.arm_state(), qos::kState, [this](const ids::ArmState& m) { board_.update([&] { arm_ = m; }); },
        SubscribeOptions{1024}));
    keep(node.subscribe<geometry_msgs::msg::TransformStamped>(
        t.raw_extrinsics(), qos::kLatched,
        [this](const geometry_msgs::msg::TransformStamped& m) { board_.update([&] { raw_ = m; }); }));
    keep(node.subscribe<geometry_msgs::msg::TransformStamped>(
        t.corrected_extrinsics(), qos::kLatched,
        [this](const geometry_msgs::msg::TransformStamped& m) { board_.update([&] { corrected_ = m; }); }));
    keep(node.subscribe<ids::ExtrinsicsQuality>(t.raw_extrinsics_quality(), qos::kLatched,
                                                [this](const ids::ExtrinsicsQuality& m) {
                                                  board_.update([&] {
                                                    quality_stamps_.push_back(msgs::to_stamp(m.header().stamp()));
                                                    if (quality_stamps_.size() > 200) quality_stamps_.pop_front();
                                                  });
                                                }));
    keep(node.subscribe<ids::DetectedObjectArray>(t.objects(), qos::kState, [this](const ids::DetectedObjectArray& m) {
      board_.update([&] {
        objects_.push_back(m);
        if (objects_.size() > 60) objects_.pop_front();
      });
    }));
    keep(node.subscribe<ids::TablePlane>(t.table(), qos::kLatched,
                                         [this](const ids::TablePlane& m) { board_.update([&] { table_ = m; }); }));
    keep(node.subscribe<ids::CalibrationStatus>(
        t.calibration_status(), qos::kLatched,
        [this](const ids::CalibrationStatus& m) { board_.update([&] { calibration_status_ = m; }); }));
  }

  void stop() {
    board_.stop();
    calibration_.stop();
    exploration_.stop();
  }

  // ---------------------------------------------------------------------------- Lab
  GroundTruth reset_scene(uint32_t seed, const std::string& scene) override {
    // A goal an earlier run of the coordinator left running (it was killed mid-goal) must end
    // before the scene is reset under it: it is cancelled on its first sign of life (the server
    // sends one every half second while a goal runs), and this waits until it has gone quiet.
    try {
      if (!exploration_.settle_predecessors(2.0, e_.goal_timeout_s())) {
        throw LabError("an earlier run's exploration goal did not stop within " +
                       std::to_string(static_cast<int>(e_.goal_timeout_s())) + " s");
      }
    } catch (const GoalClientStopped&) {
      throw LabStopped();
    }
    uint32_t previous_trial = 0;
    {
      std::lock_guard<std::mutex> lock(board_.mutex());
      if (truth_) previous_trial = truth_->trial();
    }
    ids::SimCommand reset;
    reset.command_id(++command_counter_);
    reset.command(ids::SimCommand_Constants::RESET_SCENE);
    reset.seed(seed);
    reset.scene(scene);
    publish_when_matched(sim_pub_, reset, "the simulator");
    return wait_for_truth("the simulator to reset the scene (is robot_sim running?)", 30.0,
                          [&] { return truth_->seed() == seed && truth_->trial() > previous_trial; });
  }

  GroundTruth ground_truth(StampNs not_before) override {
    return wait_for_truth("ground truth", 10.0, [&] { return msgs::to_stamp(truth_->header().stamp()) >= not_before; });
  }

  StampNs move_arm(const Vector3& position, double yaw) override {
    ids::ArmCommand command;
    const uint64_t id = ++command_counter_;
    command.command_id(id);
    command.target_tool_pose(msgs::to_pose(robot::tool_pose_pointing_down(position, yaw)));
    command.max_linear_speed(0.25);
    publish_when_matched(arm_pub_, command, "the arm driver");
    std::unique_lock<std::mutex> lock(board_.mutex());
    wait(lock, e_.motion_timeout_s(), "the arm (is robot_sim or the robot driver running?)",
         [&] { return arm_ && arm_->last_command_id() == id && arm_->active_command_id() != id; });
    if (arm_->last_result() != ids::ArmState_Constants::RESULT_SUCCEEDED) {
      throw LabError("the arm did not reach (" + std::to_string(position.x()) + ", " + std::to_string(position.y()) +
                     ", " + std::to_string(position.z()) + "): result " + std::to_string(arm_->last_result()));
    }
    return msgs::to_stamp(arm_->header().stamp());
  }

  std::pair<Isometry3, StampNs> settled_extrinsics(StampNs not_before, uint32_t frames) override {
    std::unique_lock<std::mutex> lock(board_.mutex());
    // Settled when the AR-tag service has averaged enough frames taken after the arm arrived.
    wait(lock, e_.extrinsics_timeout_s(),
         "AR-tag extrinsics from frames at the tag pose (is artag_extrinsics running?)", [&] {
           uint32_t after = 0;
           for (StampNs stamp : quality_stamps_) after += stamp >= not_before ? 1 : 0;
           return after >= frames && raw_ && msgs::to_stamp(raw_->header().stamp()) >= not_before;
         });
    const StampNs raw_stamp = msgs::to_stamp(raw_->header().stamp());
    const Isometry3 X_raw = msgs::to_eigen(raw_->transform());
    // The calibration applies its correction to these raw extrinsics and republishes.
    wait(lock, 20.0, "the calibration service to publish corrected extrinsics",
         [&] { return corrected_ && msgs::to_stamp(corrected_->header().stamp()) >= raw_stamp; });
    return {X_raw, raw_stamp};
  }

  std::vector<VisionFrame> vision(StampNs not_before, StampNs extrinsics_not_before, uint32_t frames,
                                  std::optional<TablePlane>* table) override {
    std::vector<VisionFrame> out;
    std::unique_lock<std::mutex> lock(board_.mutex());
    wait(lock, e_.vision_timeout_s(), "object lists from perception taken after the arm left (is perception running?)",
         [&] {
           out.clear();
           for (const auto& f : objects_) {
             if (msgs::to_stamp(f.header().stamp()) >= not_before &&
                 msgs::to_stamp(f.extrinsics_stamp()) >= extrinsics_not_before)
               out.push_back(to_frame(f));
           }
           return out.size() >= frames;
         });
    if (table_) {
      const auto& c = table_->coefficients();
      *table = TablePlane(c[0], c[1], c[2], c[3]);
    }
    return out;
  }

  CalibrationState clear_calibration() override {
    ids::CalibrationGoal goal;
    goal.command(ids::CalibrationGoal_Constants::CLEAR);
    // Before the first raw extrinsics the service publishes no status: the result is the word.
    return calibrate(goal, /*wait_for_status=*/false);
  }

  CalibrationState add_calibration_pair(const std::string& object_id, const Vector3& p_Camera,
                                        const Vector3& p_Base) override {
    ids::CalibrationGoal goal;
    goal.command(ids::CalibrationGoal_Constants::ADD_PAIRS);
    ids::CentroidPair pair;
    pair.object_id(object_id);
    pair.vision_centroid_camera(msgs::to_point(p_Camera));
    pair.touch_centroid_base(msgs::to_point(p_Base));
    goal.pairs().push_back(pair);
    return calibrate(goal, /*wait_for_status=*/true);
  }

  BehaviourReply run_behaviour(const BehaviourCall& call) override {
    ids::ExplorationGoal goal;
    goal.behavior(call.behaviour);
    goal.estimate(msgs::to_point(call.estimate));
    goal.object_size(call.object_size);
    goal.timeout(call.timeout_s);
    goal.region_min(msgs::to_point(call.region_min));
    goal.region_max(msgs::to_point(call.region_max));
    for (const auto& [name, value] : call.parameters) {
      ids::NamedValue v;
      v.name(name);
      v.value(value);
      goal.parameters().push_back(v);
    }
    // The goal's own timeout bounds the behaviour; the call waits a little longer for its result.
    const auto outcome = call_goal(exploration_, goal, call.timeout_s + 10.0);
    BehaviourReply reply;
    reply.message = outcome.message;
    reply.server_restarts = outcome.server_restarts;
    if (outcome.server_restarts > 0) context_.diagnostics.count("exploration/restarted_during_goal");
    if (!outcome.result) {
      reply.status = BehaviourReply::Status::kNoAnswer;
      context_.diagnostics.count("exploration/no_answer");
      return reply;
    }
    const auto& r = *outcome.result;
    reply.status = to_reply_status(r.status());
    reply.attempts = static_cast<int>(r.attempts());
    for (const auto& p : r.points()) reply.points[p.name()] = msgs::to_eigen(p.point());
    for (const auto& v : r.values()) reply.values[v.name()] = v.value();
    for (const auto& p : r.contact_points()) reply.contact_points.push_back(msgs::to_eigen(p));
    for (const auto& p : r.scan()) {
      reply.scan.push_back({msgs::to_eigen(p.point()), static_cast<int>(p.finger()), static_cast<int>(p.sensor())});
    }
    for (const auto& o : r.objects()) {
      FoundObject found;
      found.label = o.label();
      found.confidence = o.confidence();
      found.X_BaseModel = msgs::to_eigen(o.pose());
      found.centre = msgs::to_eigen(o.centre());
      found.extent = msgs::to_eigen(o.extent());
      found.top = o.top();
      for (const auto& p : o.points()) found.points.push_back(msgs::to_eigen(p));
      reply.objects.push_back(std::move(found));
    }
    return reply;
  }

  FingerBaseResult measure_finger_base(uint32_t samples, double timeout_s) override {
    ids::FingerCalibrationRequest request;
    const std::string id = "coordinator-" + std::to_string(++command_counter_);
    request.request_id(id);
    request.action(ids::FingerCalibrationRequest_Constants::MEASURE_BASE);
    request.samples(samples);
    for (auto& selected : request.sensors()) selected = true;
    // finger_sensing's answer, or why there is none. No answer is not fatal (the search can run
    // on the values in use), so a timeout here is returned, not thrown; a stop still ends the run.
    try {
      publish_when_matched(finger_base_pub_, request, "finger_sensing", timeout_s);
      std::unique_lock<std::mutex> lock(board_.mutex());
      const ids::FingerCalibrationReply* reply = nullptr;
      wait(lock, timeout_s, "finger_sensing's answer to the base measurement", [&] {
        for (const auto& r : finger_base_replies_) {
          if (r.request_id() == id) reply = &r;
        }
        return reply != nullptr;
      });
      if (!reply->ok()) context_.diagnostics.count("finger_base/refused");
      return {reply->ok(), reply->message()};
    } catch (const LabError& error) {
      context_.diagnostics.count("finger_base/no_answer");
      return {false, error.what()};
    }
  }

  std::vector<Vector3> camera_points(StampNs not_before) override {
    // 4.9 MB a frame at 15 Hz: subscribed only while a frame is wanted.
    std::optional<sensor_msgs::msg::PointCloud2> cloud;
    Subscription subscription = context_.node.subscribe<sensor_msgs::msg::PointCloud2>(
        points_topic_, qos::kSensorLarge, [&](const sensor_msgs::msg::PointCloud2& m) {
          if (msgs::to_stamp(m.header().stamp()) < not_before) return;
          board_.update([&] {
            if (!cloud) cloud = m;
          });
        });
    {
      std::unique_lock<std::mutex> lock(board_.mutex());
      wait(lock, e_.vision_timeout_s(), "a camera cloud on " + points_topic_ + " (is camera_capture running?)",
           [&] { return cloud.has_value(); });
    }
    subscription = Subscription();  // no callback runs past here
    static const char* const kRequired[] = {"x", "y", "z", nullptr};
    const std::string problem = msgs::validate_point_cloud(*cloud, kRequired);
    if (!problem.empty()) {
      context_.diagnostics.count("camera_points/bad_cloud");
      throw LabError("bad camera cloud: " + problem);
    }
    const int x = msgs::field_offset(*cloud, "x"), y = msgs::field_offset(*cloud, "y"),
              z = msgs::field_offset(*cloud, "z");
    const size_t count = static_cast<size_t>(cloud->width()) * cloud->height(), step = cloud->point_step();
    std::vector<Vector3> points;
    points.reserve(count / 4);
    const uint8_t* data = cloud->data().data();
    for (size_t i = 0; i < count; ++i) {
      float v[3];
      std::memcpy(&v[0], data + i * step + x, 4);
      std::memcpy(&v[1], data + i * step + y, 4);
      std::memcpy(&v[2], data + i * step + z, 4);
      if (std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2])) points.emplace_back(v[0], v[1], v[2]);
    }
    return points;
  }

  std::pair<Isometry3, CameraToBase> latest_extrinsics() override {
    std::unique_lock<std::mutex> lock(board_.mutex());
    wait(lock, 20.0, "the raw and the corrected extrinsics", [&] { return raw_ && corrected_; });
    const Isometry3 X_corrected = msgs::to_eigen(corrected_->transform());
    // The status's camera scale, when it came with these corrected extrinsics (as perception
    // applies it); a status of another revision: none.
    const bool same_revision =
        calibration_status_ &&
        msgs::to_eigen(calibration_status_->corrected_extrinsics().transform()).isApprox(X_corrected, 1e-9);
    const double scale = same_revision ? camera_scale_of(*calibration_status_) : 1.0;
    return {msgs::to_eigen(raw_->transform()), CameraToBase(X_corrected, scale)};
  }

  void progress(const Progress& p) override {
    ids::ExperimentProgress m;
    m.header(msgs::make_header(wall_now_ns(), ""));
    m.experiment(p.experiment);
    m.phase(p.phase);
    m.seed(p.seed);
    m.seed_index(p.seed_index);
    m.seed_count(p.seed_count);
    m.step(p.step);
    m.message(p.message);
    m.finished(p.finished);
    progress_pub_.publish(m);
    // One line a seed (Table I) and a trial (Table II) on the console, for the person running the
    // main job; every step goes to the log.
    if (p.phase == "seed_done" || p.phase == "trial" || p.phase == "retry" || p.phase == "skipped" ||
        p.phase == "search_done") {
      const char* what = p.experiment == "handle_search"     ? "[table 2] trial "
                         : p.experiment == "occluded_search" ? "[occluded] search "
                                                             : "[table 1] seed ";
      std::cout << what << p.seed_index + 1 << "/" << p.seed_count << " (seed " << p.seed << "): " << p.phase << ": "
                << p.message << "\n"
                << std::flush;
    }
    if (p.finished) {
      PF_LOG(Info) << p.phase << (p.message.empty() ? "" : ": ") << p.message;
    } else {
      PF_LOG(Info) << "[seed " << p.seed << " " << p.seed_index + 1 << "/" << p.seed_count << "] " << p.phase
                   << (p.message.empty() ? "" : ": ") << p.message;
    }
  }

  std::string scene() {
    std::lock_guard<std::mutex> lock(board_.mutex());
    return truth_ ? truth_->scene() : "";
  }

 private:
  static GoalClientOptions client_options(const pb::CoordinatorConfig& config, const std::string& instance) {
    GoalClientOptions o;
    o.client_name = "coordinator";
    o.server_instance = instance;
    o.diagnostics_topic = config.topics().diagnostics();
    return o;
  }

  void keep(Subscription subscription) { subscriptions_.push_back(std::move(subscription)); }

  template <class Client, class Goal>
  typename Client::Outcome call_goal(Client& client, const Goal& goal, double timeout_s) {
    try {
      return client.call(goal, timeout_s);
    } catch (const GoalClientStopped&) {
      throw LabStopped();
    }
  }

  // With `wait_for_status`, returns the status the calibration service published after the
  // change (it holds the corrected extrinsics in use); otherwise what the result says.
  CalibrationState calibrate(const ids::CalibrationGoal& goal, bool wait_for_status) {
    uint32_t revision_before = 0;
    {
      std::lock_guard<std::mutex> lock(board_.mutex());
      if (calibration_status_) revision_before = calibration_status_->revision();
    }
    const auto outcome = call_goal(calibration_, goal, e_.goal_timeout_s());
    if (!outcome.result) throw LabError("the calibration service did not answer: " + outcome.message);
    const auto& result = *outcome.result;
    if (result.status() != goal_status::SUCCEEDED) throw LabError("calibration refused: " + outcome.message);
    CalibrationState state;
    state.update = result.update();
    state.pair_count = result.pair_count();
    state.degenerate = result.degenerate();
    state.message = result.message();
    if (!wait_for_status) return state;
    std::unique_lock<std::mutex> lock(board_.mutex());
    // The status with this change: the pairs the result names, and a newer revision than before
    // the goal (the service persists its revision, so a restarted one never goes back).
    wait(lock, 20.0, "the calibration status with " + std::to_string(result.pair_count()) + " pairs", [&] {
      return calibration_status_ && calibration_status_->pair_count() == result.pair_count() &&
             calibration_status_->revision() > revision_before;
    });
    state.update = calibration_status_->update();
    state.X_BaseCamera_corrected = msgs::to_eigen(calibration_status_->corrected_extrinsics().transform());
    state.camera_xy_scale = camera_scale_of(*calibration_status_);
    state.revision = calibration_status_->revision();
    return state;
  }

  template <class Ready>
  GroundTruth wait_for_truth(const std::string& what, double timeout_s, Ready ready) {
    std::unique_lock<std::mutex> lock(board_.mutex());
    wait(lock, timeout_s, what, [&] { return truth_ && ready(); });
    return to_truth(*truth_);
  }

  // A sample written before the peer's reader is matched never reaches it (volatile QoS): wait
  // for the match (the peer being up) first; matching changes nothing on the board, so poll.
  template <class T>
  void publish_when_matched(const Publisher<T>& publisher, const T& sample, const std::string& peer,
                            double timeout_s = 60.0) {
    {
      std::unique_lock<std::mutex> lock(board_.mutex());
      wait(
          lock, timeout_s, peer + " to be listening (is it running?)",
          [&] { return publisher.matched_subscribers() > 0; }, std::chrono::milliseconds(20));
    }
    publisher.publish(sample);
  }

  template <class Ready>
  void wait(std::unique_lock<std::mutex>& lock, double timeout_s, const std::string& what, Ready ready,
            std::chrono::milliseconds poll = std::chrono::milliseconds(0)) {
    switch (board_.wait(lock, timeout_s, ready, poll)) {
      case Condition::Wait::kReady:
        return;
      case Condition::Wait::kStopped:
        throw LabStopped();
      case Condition::Wait::kTimedOut:
        throw LabError("timed out after " + std::to_string(static_cast<int>(timeout_s)) + " s waiting for " + what);
    }
  }

  ServiceContext& context_;
  std::string points_topic_;
  const pb::SceneCalibrationExperiment& e_;
  CalibrationClient calibration_;
  ExplorationClient exploration_;
  Publisher<ids::SimCommand> sim_pub_;
  Publisher<ids::ArmCommand> arm_pub_;
  Publisher<ids::ExperimentProgress> progress_pub_;
  Publisher<ids::FingerCalibrationRequest> finger_base_pub_;
  std::deque<ids::FingerCalibrationReply> finger_base_replies_;
  std::vector<Subscription> subscriptions_;
  uint64_t command_counter_ = static_cast<uint64_t>(wall_now_ns());  // unique across restarts

  Condition board_;
  std::optional<ids::SimGroundTruth> truth_;
  std::optional<ids::ArmState> arm_;
  std::optional<geometry_msgs::msg::TransformStamped> raw_, corrected_;
  std::optional<ids::CalibrationStatus> calibration_status_;
  std::optional<ids::TablePlane> table_;
  std::deque<StampNs> quality_stamps_;            // recent AR-tag frames
  std::deque<ids::DetectedObjectArray> objects_;  // recent object lists
};

struct CoordinatorService::Impl {
  ServiceContext& context;
  pb::CoordinatorConfig config;
  DdsLab lab;
  std::thread worker;

  Impl(ServiceContext& ctx, const pb::CoordinatorConfig& cfg)
      : context(ctx), config(with_environment(cfg)), lab(ctx, config) {}

  // The main job's knobs (tools/demo.sh): PROXFUSION_HANDLE_TRIALS, PROXFUSION_HANDLE_SEEDS and
  // PROXFUSION_HANDLE_SCENE replace handle_search's trials_per_seed, seeds and scene;
  // PROXFUSION_TABLE1=off skips Table I, PROXFUSION_TABLE2=off Table II and
  // PROXFUSION_OCCLUDED=off the occluded search; PROXFUSION_OCCLUDED_SEEDS replaces the seeds of
  // every occluded scene and PROXFUSION_OCCLUDED_SCENES keeps only the scenes it names (a name
  // the config does not list is added, its region from vision). Seed lists are comma-separated
  // numbers and ranges ("1,2,3", "1-20"). A bad value is an error at start (exit 2), like a bad
  // config.
  static pb::CoordinatorConfig with_environment(pb::CoordinatorConfig config) {
    // A whole number in 1..100000, or 0 when `text` is not one.
    const auto whole = [](const std::string& text) -> uint32_t {
      size_t used = 0;
      unsigned long value = 0;
      try {
        value = std::stoul(text, &used);
      } catch (const std::exception&) {
        return 0;
      }
      return used == text.size() && value <= 100000 ? static_cast<uint32_t>(value) : 0;
    };
    const auto positive = [&](const std::string& text, const std::string& name) {
      const uint32_t value = whole(text);
      if (value == 0) throw ConfigError(name + "=" + text + ": expected a positive whole number");
      return value;
    };
    const auto seed_list = [&](const std::string& text, const std::string& name) {
      std::vector<uint32_t> seeds;
      const auto bad = [&](const std::string& why) { return ConfigError(name + "=" + text + ": " + why); };
      std::stringstream list(text);
      for (std::string item; std::getline(list, item, ',');) {
        const size_t dash = item.find('-');
        const uint32_t first = whole(item.substr(0, dash));
        const uint32_t last = dash == std::string::npos ? first : whole(item.substr(dash + 1));
        if (first == 0 || last == 0) throw bad("'" + item + "' is not a seed (1, 2, ...) or a range of them (1-20)");
        if (last < first || last - first >= 10000) throw bad("the range " + item + " runs backwards or is too long");
        for (uint32_t seed = first; seed <= last; ++seed) seeds.push_back(seed);
      }
      if (seeds.empty()) throw bad("expected seeds such as 1,2,3 or 1-20");
      return seeds;
    };
    const auto on_off = [](const std::string& text, const std::string& name) {
      if (text != "on" && text != "off") throw ConfigError(name + "=" + text + ": expected on or off");
      return text == "on";
    };
    if (const std::string trials = env_or("PROXFUSION_HANDLE_TRIALS", ""); !trials.empty()) {
      config.mutable_handle_search()->set_trials_per_seed(positive(trials, "PROXFUSION_HANDLE_TRIALS"));
    }
    if (const std::string scene = env_or("PROXFUSION_HANDLE_SCENE", ""); !scene.empty()) {
      config.mutable_handle_search()->set_scene(scene);
    }
    if (const std::string table1 = env_or("PROXFUSION_TABLE1", ""); !table1.empty()) {
      config.set_run_scene_calibration(on_off(table1, "PROXFUSION_TABLE1"));
    }
    if (const std::string seeds = env_or("PROXFUSION_HANDLE_SEEDS", ""); !seeds.empty()) {
      auto* h = config.mutable_handle_search();
      h->clear_seeds();
      for (uint32_t seed : seed_list(seeds, "PROXFUSION_HANDLE_SEEDS")) h->add_seeds(seed);
    }
    if (const std::string table2 = env_or("PROXFUSION_TABLE2", ""); !table2.empty()) {
      if (!on_off(table2, "PROXFUSION_TABLE2")) config.clear_handle_search();
    }
    if (const std::string scenes = env_or("PROXFUSION_OCCLUDED_SCENES", ""); !scenes.empty()) {
      auto* o = config.mutable_occluded_search();
      pb::OccludedSearchExperiment kept = *o;
      kept.clear_scenes();
      std::stringstream list(scenes);
      for (std::string name; std::getline(list, name, ',');) {
        if (name.empty()) throw ConfigError("PROXFUSION_OCCLUDED_SCENES=" + scenes + ": an empty scene name");
        const auto listed = std::find_if(o->scenes().begin(), o->scenes().end(),
                                         [&](const pb::OccludedScene& s) { return s.scene() == name; });
        if (listed != o->scenes().end()) {
          *kept.add_scenes() = *listed;
        } else {
          kept.add_scenes()->set_scene(name);
        }
      }
      *o = kept;
    }
    if (const std::string seeds = env_or("PROXFUSION_OCCLUDED_SEEDS", "");
        !seeds.empty() && config.has_occluded_search()) {
      const std::vector<uint32_t> list = seed_list(seeds, "PROXFUSION_OCCLUDED_SEEDS");
      for (auto& scene : *config.mutable_occluded_search()->mutable_scenes()) {
        scene.clear_seeds();
        for (uint32_t seed : list) scene.add_seeds(seed);
      }
    }
    if (const std::string occluded = env_or("PROXFUSION_OCCLUDED", ""); !occluded.empty()) {
      if (!on_off(occluded, "PROXFUSION_OCCLUDED")) config.clear_occluded_search();
    }
    return config;
  }
  ~Impl() {
    lab.stop();
    if (worker.joinable()) worker.join();
  }

  void run() {
    const std::string state_dir = env_or("PROXFUSION_STATE_DIR", config.state_dir());
    const std::string report_dir = env_or("PROXFUSION_REPORT_DIR", config.report_dir());
    // One store per experiment; both stay until the whole job is done, so a restart during
    // Table II reports Table I from its store without running it again.
    const DurableStore table1_store(state_dir + "/experiment.state.textproto");
    const DurableStore table2_store(state_dir + "/handle_search.state.textproto");
    const DurableStore occluded_store(state_dir + "/occluded_search.state.textproto");
    const DurableStore job_end_store(state_dir + "/job_done.textproto");
    if (job_already_done(job_end_store)) return;
    uint32_t failures = 0;
    std::string failure_message;
    if (config.run_scene_calibration()) {
      pb::SceneCalibrationReport report = run_scene_calibration(lab, config.scene_calibration(), table1_store);
      report.set_scene(lab.scene());
      std::string written = report_dir + "/table1.json";
      try {
        make_dirs(report_dir);
        write_json(report, report_dir + "/table1.json");
        for (const auto& run : report.runs()) {
          if (run.cubes_size() == 0) continue;
          draw_offsets(run, false, report_dir + "/fig5_before_calibration.png");
          draw_offsets(run, true, report_dir + "/fig5_after_calibration.png");
          written += ", " + report_dir + "/fig5_before_calibration.png, " + report_dir + "/fig5_after_calibration.png";
          break;
        }
      } catch (const std::exception& error) {
        PF_LOG(Error) << "cannot write the report: " << error.what();
        context.diagnostics.count("report/write_failed");
      }
      std::cout << "\n" << format_table(report) << "  report: " << written << "\n" << std::flush;
      if (report.failed_seeds_size() > 0) {
        failures += static_cast<uint32_t>(report.failed_seeds_size());
        failure_message = std::to_string(report.failed_seeds_size()) + " seed(s) failed every try";
      }
      lab.progress({"scene_calibration", "finished", "report in " + report_dir, 0,
                    static_cast<uint32_t>(report.seeds_size()), static_cast<uint32_t>(report.seeds_size()), 0,
                    !config.has_handle_search() && !config.has_occluded_search()});
    }

    if (config.has_handle_search()) {
      const pb::HandleSearchReport table2 =
          run_handle_search(lab, config.handle_search(), config.scene_calibration(), table2_store, report_dir);
      std::string written2 = report_dir + "/table2.json";
      try {
        make_dirs(report_dir);
        write_json(table2, report_dir + "/table2.json");
        draw_bearings(table2, report_dir + "/table2_bearings.png");
        written2 += ", " + report_dir + "/table2_bearings.png";
        if (table2.has_merged_cloud() && table2.merged_cloud().failure().empty())
          written2 += ", " + table2.merged_cloud().pcd() + ", " + table2.merged_cloud().png();
      } catch (const std::exception& error) {
        PF_LOG(Error) << "cannot write the report: " << error.what();
        context.diagnostics.count("report/write_failed");
      }
      std::cout << "\n" << format_handle_table(table2) << "  report: " << written2 << "\n" << std::flush;
      if (table2.failed_trials() > 0) {
        failures += table2.failed_trials();
        failure_message += (failure_message.empty() ? "" : "; ") + std::to_string(table2.failed_trials()) +
                           " handle trial(s) failed every try";
      }
      lab.progress({"handle_search", "finished", "report in " + report_dir, 0, table2.trials(), table2.trials(), 0,
                    !config.has_occluded_search()});
    }

    if (config.has_occluded_search()) {
      const pb::OccludedSearchReport occluded =
          run_occluded_search(lab, config.occluded_search(), config.scene_calibration(), occluded_store, report_dir);
      std::string written = report_dir + "/occluded_search.json";
      try {
        make_dirs(report_dir);
        write_json(occluded, written);
        if (config.occluded_search().draw_searches()) written += ", " + report_dir + "/occluded_search/*.png";
      } catch (const std::exception& error) {
        PF_LOG(Error) << "cannot write the report: " << error.what();
        context.diagnostics.count("report/write_failed");
      }
      std::cout << "\n" << format_occluded_table(occluded) << "  report: " << written << "\n" << std::flush;
      if (occluded.failed_searches() > 0) {
        failures += occluded.failed_searches();
        failure_message += (failure_message.empty() ? "" : "; ") + std::to_string(occluded.failed_searches()) +
                           " occluded search(es) failed every try";
      }
      lab.progress({"occluded_search", "finished", "report in " + report_dir, 0, occluded.searches(),
                    occluded.searches(), 0, true});
    }
    if (failures > 0) {
      context.diagnostics.set_health(Health::kError, failure_message);
      context.exit_code = config.failed_seeds_exit_code();
    }
    // The job's end first, then the progress it replaces: a standby that takes over between the
    // two finds the end; one that takes over before it finds the progress and resumes.
    pb::CoordinatorJobEnd end;
    end.set_finished_ns(wall_now_ns());
    end.set_exit_code(context.exit_code);
    end.set_failure(failure_message);
    end.set_replica(context.replica);
    end.set_report_dir(report_dir);
    try {
      job_end_store.save(end);
    } catch (const std::exception& error) {
      // The reports are written all the same. The stores stay: a successor then carries every
      // seed over and only writes the reports again, where without them it would run the job.
      PF_LOG(Error) << error.what() << "; the experiments' progress stays in " << state_dir;
      context.diagnostics.count("state/write_failed");
      return;
    }
    for (const DurableStore* store : {&table1_store, &table2_store, &occluded_store}) {
      try {
        store->remove();  // the job is over; the next run starts from scratch
      } catch (const std::exception& error) {
        PF_LOG(Error) << error.what();
      }
    }
  }

  // True when the job in this state folder is already done (its end is in `store`): this
  // replica ends the same way, with the same exit code, and runs nothing. Which end counts:
  //  - ACTIVE_STANDBY (context.elected): every end. A replica becomes active after the job ended
  //    when it takes over from the one that finished it, but also when it comes back (restart
  //    policy, a later `up` on the same volume) after the whole group had gone; neither may run
  //    the job again. A new job needs a new state folder (compose: `down -v`) or the end removed.
  //  - SINGLE: none. A lone coordinator that starts is a new run (the demo run again); its end
  //    is an earlier run's and is removed.
  bool job_already_done(const DurableStore& store) {
    pb::CoordinatorJobEnd end;
    std::string why;
    const auto status = store.load(&end, &why);
    if (status == DurableStore::LoadStatus::kCorruptMovedAside) {
      // Unreadable: moved aside by load(); the job resumes from its stores, or starts.
      PF_LOG(Warn) << "the job's end in " << store.path() << " is unreadable: " << why;
      context.diagnostics.count("state/corrupt");
    }
    if (status != DurableStore::LoadStatus::kLoaded) return false;
    if (context.elected) {
      PF_LOG(Info) << (context.predecessor.empty() ? std::string("active")
                                                   : "took over from " + context.predecessor + ",")
                   << " and the job was finished by " << (end.replica().empty() ? "another replica" : end.replica())
                   << " (" << to_seconds(wall_now_ns() - end.finished_ns()) << " s ago, exit code " << end.exit_code()
                   << ", reports in " << end.report_dir()
                   << "): nothing to run (a new job needs a new state folder, or " << store.path() << " removed)";
      context.exit_code = end.exit_code();
      if (end.exit_code() != 0) context.diagnostics.set_health(Health::kError, end.failure());
      lab.progress(
          {"job", "finished", "finished by " + end.replica() + ", reports in " + end.report_dir(), 0, 0, 0, 0, true});
      return true;
    }
    PF_LOG(Info) << "starting a new job (" << store.path() << " holds an earlier run's end)";
    try {
      store.remove();
    } catch (const std::exception& error) {
      // Harmless here: a lone coordinator never honours an end; the next save replaces it.
      PF_LOG(Error) << error.what();
    }
    return false;
  }
};

CoordinatorService::CoordinatorService(ServiceContext& context, const pb::CoordinatorConfig& config)
    : impl_(std::make_unique<Impl>(context, config)) {
  Impl& s = *impl_;
  s.worker = std::thread([&s, &context] {
    try {
      s.run();
      if (s.config.exit_when_done()) context.executor.stop();
    } catch (const LabStopped&) {
      // shutting down; the progress is on disk for the next start
    } catch (const std::exception& error) {
      PF_LOG(Error) << "experiment failed: " << error.what();
      context.diagnostics.set_health(Health::kError, error.what());
    }
  });
}

CoordinatorService::~CoordinatorService() = default;

}  // namespace proxfusion::coordinator
