#include "proxfusion/exploration/exploration_service.h"

#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "proxfusion/common/log.h"
#include "proxfusion/exploration/find_object_centroid.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/robot/gripper_model.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::exploration {

namespace ids = proxfusion_msgs::msg;

namespace {

CentroidParameters to_parameters(const pb::ExplorationConfig& config) {
  const auto& c = config.centroid_search();
  CentroidParameters p;
  p.open_width = c.open_width();
  p.search_radius = c.search_radius();
  p.eps_table = c.eps_table();
  p.eps_cube = c.eps_cube();
  p.approach_height = c.approach_height();
  p.fast_speed = c.fast_speed();
  p.slow_speed = c.slow_speed();
  p.coarse_step = c.coarse_step();
  p.fine_step = c.fine_step();
  p.edge_gap = c.edge_gap();
  p.edge_step = c.edge_step();
  p.centre_tolerance = c.centre_tolerance();
  p.max_attempts = static_cast<int>(c.max_attempts());
  p.sweep_margin = c.sweep_margin();
  p.max_steps = static_cast<int>(c.max_steps());
  p.gripper = robot::from_proto(config.gripper());
  return p;
}

}  // namespace

// The Hand over DDS. Callbacks (executor thread) store the robot's state; the behaviour (worker
// thread) waits on it.
class DdsHand : public Hand {
 public:
  DdsHand(const pb::ExplorationConfig& config, Publisher<ids::ArmCommand> arm, Publisher<ids::GripperCommand> gripper,
          Publisher<ids::ExplorationFeedback> feedback)
      : config_(config), arm_pub_(std::move(arm)), gripper_pub_(std::move(gripper)), feedback_(std::move(feedback)) {}

  // ---- fed by the executor thread
  void on_arm_state(const ids::ArmState& state) {
    std::lock_guard<std::mutex> lock(mutex_);
    arm_ = state;
    have_arm_ = true;
    if (goal_start_ == 0) goal_start_ = msgs::to_stamp(state.header().stamp());
    changed_.notify_all();
  }
  void on_gripper_state(const ids::GripperState& state) {
    std::lock_guard<std::mutex> lock(mutex_);
    gripper_state_ = state;
    have_gripper_ = true;
    changed_.notify_all();
  }
  void on_finger_state(const ids::FingerState& state) {
    std::lock_guard<std::mutex> lock(mutex_);
    fingers_.push_back(state);
    while (fingers_.size() > 256) fingers_.pop_front();
    changed_.notify_all();
  }
  /// Stops the running behaviour at its next wait.
  void stop(BehaviourStopped::Why why) {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = why;
    changed_.notify_all();
  }
  void start_goal(const std::string& goal_id) {
    std::lock_guard<std::mutex> lock(mutex_);
    goal_id_ = goal_id;
    stop_.reset();
    goal_start_ = have_arm_ ? msgs::to_stamp(arm_.header().stamp()) : 0;
  }

  // ---- the Hand, used by the worker thread
  MotionOutcome move_to(const Isometry3& X_BaseTool, double speed) override {
    ids::ArmCommand command;
    const uint64_t id = next_id();
    command.command_id(id);
    command.target_tool_pose(msgs::to_pose(X_BaseTool));
    command.max_linear_speed(speed);
    publish_when_matched(arm_pub_, command, "the arm driver");
    std::unique_lock<std::mutex> lock(mutex_);
    wait(lock, config_.motion_timeout_s(), "the arm to finish a motion",
         [&] { return have_arm_ && arm_.last_command_id() == id && arm_.active_command_id() != id; });
    done_stamp_ = msgs::to_stamp(arm_.header().stamp());
    switch (arm_.last_result()) {
      case ids::ArmState_Constants::RESULT_SUCCEEDED:
        return MotionOutcome::kReached;
      case ids::ArmState_Constants::RESULT_COLLISION:
        return MotionOutcome::kCollision;
      case ids::ArmState_Constants::RESULT_REJECTED:
        return MotionOutcome::kRejected;
      default:
        return MotionOutcome::kPreempted;
    }
  }

  MotionOutcome set_gripper(double width, bool stop_on_contact, double speed) override {
    ids::GripperCommand command;
    const uint64_t id = next_id();
    command.command_id(id);
    command.width(width);
    command.max_speed(speed);
    command.stop_on_contact(stop_on_contact);
    publish_when_matched(gripper_pub_, command, "the gripper driver");
    std::unique_lock<std::mutex> lock(mutex_);
    wait(lock, config_.motion_timeout_s(), "the gripper to stop", [&] {
      return have_gripper_ && gripper_state_.last_command_id() == id && gripper_state_.active_command_id() != id;
    });
    done_stamp_ = msgs::to_stamp(gripper_state_.header().stamp());
    switch (gripper_state_.last_result()) {
      case ids::GripperState_Constants::RESULT_CONTACT:
        return MotionOutcome::kContact;
      case ids::GripperState_Constants::RESULT_REJECTED:
        return MotionOutcome::kRejected;
      case ids::GripperState_Constants::RESULT_PREEMPTED:
        return MotionOutcome::kPreempted;
      default:
        return MotionOutcome::kReached;
    }
  }

  FingerReading fingers() override {
    std::unique_lock<std::mutex> lock(mutex_);
    // The first finger sample taken at or after the end of the last motion: the readings are
    // where the hand now is.
    const ids::FingerState* found = nullptr;
    wait(lock, config_.sample_timeout_s(), "a finger sample after the motion", [&] {
      for (const auto& f : fingers_) {
        if (msgs::to_stamp(f.header().stamp()) >= done_stamp_) {
          found = &f;
          return true;
        }
      }
      return false;
    });
    return to_reading(*found);
  }

  std::vector<FingerReading> finger_samples(int count) override {
    std::unique_lock<std::mutex> lock(mutex_);
    std::vector<const ids::FingerState*> found;
    wait(lock, config_.sample_timeout_s(), "finger samples after the motion", [&] {
      found.clear();
      for (const auto& f : fingers_) {
        if (msgs::to_stamp(f.header().stamp()) >= done_stamp_) found.push_back(&f);
      }
      return static_cast<int>(found.size()) >= count;
    });
    std::vector<FingerReading> out;
    for (int k = 0; k < count; ++k) out.push_back(to_reading(*found[static_cast<size_t>(k)]));
    return out;
  }

  Isometry3 tool_pose() override {
    // A service that has just started may get a goal before the arm's first state.
    std::unique_lock<std::mutex> lock(mutex_);
    wait(lock, config_.motion_timeout_s(), "the arm's state", [&] { return have_arm_; });
    return msgs::to_eigen(arm_.tool_pose());
  }

  void report(const std::string& phase, int attempt) override {
    ids::ExplorationFeedback feedback;
    std::string goal;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      goal = goal_id_;
      feedback.header(arm_.header());
      feedback.tool_pose(arm_.tool_pose());
    }
    feedback.goal_id(goal);
    feedback.status(ids::GoalStatus_Constants::EXECUTING);
    feedback.phase(phase);
    feedback.attempt(static_cast<uint32_t>(attempt));
    feedback_.publish(feedback);
  }

  StampNs last_stamp() {
    std::lock_guard<std::mutex> lock(mutex_);
    return msgs::to_stamp(arm_.header().stamp());
  }
  /// Robot time at the start of the current goal (its first arm state if none had come before).
  StampNs goal_start() {
    std::lock_guard<std::mutex> lock(mutex_);
    return goal_start_;
  }

 private:
  static FingerReading to_reading(const ids::FingerState& state) {
    FingerReading r;
    for (int i = 0; i < robot::kSensorCount; ++i) {
      // finger_sensing reports +inf out of range and 0 in contact; `valid` says which x to use.
      r.x[i] = state.x()[i];
      r.valid[i] = state.valid()[i];
      r.contact[i] = state.sai()[i];
      r.S[i] = msgs::to_eigen(state.s()[i]);
    }
    r.gripper_width = state.gripper_width();
    return r;
  }

  uint64_t next_id() {
    // Unique across restarts of this service (the arm may still report an older id).
    static std::atomic<uint64_t> counter{static_cast<uint64_t>(wall_now_ns())};
    return ++counter;
  }

  // A command written before the driver's reader is matched would never reach it (volatile QoS):
  // wait for the match first.
  template <class T>
  void publish_when_matched(const Publisher<T>& publisher, const T& sample, const char* who) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      const auto deadline =
          std::chrono::steady_clock::now() + std::chrono::duration<double>(config_.motion_timeout_s());
      while (publisher.matched_subscribers() == 0) {
        if (stop_) throw BehaviourStopped(*stop_, "stopped");
        if (std::chrono::steady_clock::now() >= deadline) {
          throw BehaviourStopped(BehaviourStopped::Why::kTimedOut, std::string("no ") + who + " listening");
        }
        changed_.wait_for(lock, std::chrono::milliseconds(20));
      }
    }
    publisher.publish(sample);
  }

  template <class Ready>
  void wait(std::unique_lock<std::mutex>& lock, double timeout_s, const char* what, Ready ready) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (!ready()) {
      if (stop_) throw BehaviourStopped(*stop_, *stop_ == BehaviourStopped::Why::kCancelled ? "cancelled" : "stopped");
      if (changed_.wait_until(lock, deadline) == std::cv_status::timeout && !ready()) {
        throw BehaviourStopped(BehaviourStopped::Why::kTimedOut, std::string("timed out waiting for ") + what);
      }
    }
    if (stop_) throw BehaviourStopped(*stop_, "cancelled");
  }

  const pb::ExplorationConfig& config_;
  Publisher<ids::ArmCommand> arm_pub_;
  Publisher<ids::GripperCommand> gripper_pub_;
  Publisher<ids::ExplorationFeedback> feedback_;
  std::mutex mutex_;
  std::condition_variable changed_;
  ids::ArmState arm_;
  ids::GripperState gripper_state_;
  bool have_arm_ = false, have_gripper_ = false;
  std::deque<ids::FingerState> fingers_;
  StampNs done_stamp_ = 0;
  std::optional<BehaviourStopped::Why> stop_;
  std::string goal_id_;
  StampNs goal_start_ = 0;
};

struct ExplorationService::Impl {
  ServiceContext& context;
  pb::ExplorationConfig config;
  std::unique_ptr<DdsHand> hand;
  Publisher<ids::ExplorationResult> result_pub;
  Publisher<ids::ExplorationFeedback> feedback_pub;
  Subscription goal_sub, cancel_sub, arm_sub, gripper_sub, finger_sub;
  std::thread worker;
  std::atomic<bool> busy{false};
  std::string active_goal;
  Executor::TimerId watchdog = 0;
  std::mutex results_mutex;
  std::map<std::string, ids::ExplorationResult> results;
  std::deque<std::string> result_order;

  Impl(ServiceContext& ctx, const pb::ExplorationConfig& cfg) : context(ctx), config(cfg) {}

  ~Impl() {
    if (hand) hand->stop(BehaviourStopped::Why::kShutdown);
    if (worker.joinable()) worker.join();
  }

  void publish_result(const ids::ExplorationResult& result) {
    {
      std::lock_guard<std::mutex> lock(results_mutex);
      results[result.goal_id()] = result;
      result_order.push_back(result.goal_id());
      while (result_order.size() > 256) {
        results.erase(result_order.front());
        result_order.pop_front();
      }
    }
    result_pub.publish(result);
  }

  void on_goal(const ids::ExplorationGoal& goal) {
    {
      std::lock_guard<std::mutex> lock(results_mutex);
      const auto seen = results.find(goal.goal_id());
      if (seen != results.end()) {
        context.diagnostics.count("goals/repeated");
        result_pub.publish(seen->second);
        return;
      }
    }
    ids::ExplorationResult result;
    result.goal_id(goal.goal_id());
    const auto reject = [&](const std::string& why) {
      context.diagnostics.count("goals/rejected");
      PF_LOG_THROTTLED(Warn, 2.0) << "goal " << goal.goal_id() << " rejected: " << why;
      result.status(ids::GoalStatus_Constants::REJECTED);
      result.message(why);
      result_pub.publish(result);  // not remembered: the same id may be retried later
    };
    if (goal.goal_id().empty()) return reject("goal without an id");
    if (busy.load() && goal.goal_id() == active_goal) {
      // The client sends a goal again until it hears of it (a goal written to a reader that was
      // not matched yet is lost): acknowledge again, keep running it.
      context.diagnostics.count("goals/repeated");
      ids::ExplorationFeedback again;
      again.goal_id(goal.goal_id());
      again.status(ids::GoalStatus_Constants::ACCEPTED);
      feedback_pub.publish(again);
      return;
    }
    if (busy.load()) return reject("busy with goal " + active_goal);
    if (goal.behavior() != ids::ExplorationGoal_Constants::FIND_OBJECT_CENTROID) {
      return reject("unknown behaviour " + std::to_string(goal.behavior()));
    }
    const Vector3 estimate = msgs::to_eigen(goal.estimate());
    if (!estimate.allFinite()) return reject("estimate is not finite");
    if (!(goal.object_size() > 0.0 && goal.object_size() < 0.2)) return reject("object size must be in (0, 0.2) m");
    if (worker.joinable()) worker.join();  // the previous goal's thread has finished

    busy = true;
    active_goal = goal.goal_id();
    hand->start_goal(goal.goal_id());
    CentroidParameters p = to_parameters(config);
    if (goal.search_radius() > 0) p.search_radius = goal.search_radius();
    const double timeout = goal.timeout() > 0 ? goal.timeout() : config.goal_timeout_s();
    DdsHand* h = hand.get();
    watchdog = context.executor.after(std::chrono::nanoseconds(from_seconds(timeout)),
                                      [h] { h->stop(BehaviourStopped::Why::kTimedOut); });
    ids::ExplorationFeedback accepted;
    accepted.goal_id(goal.goal_id());
    accepted.status(ids::GoalStatus_Constants::ACCEPTED);
    feedback_pub.publish(accepted);
    context.diagnostics.count("goals/accepted");
    const std::string id = goal.goal_id();
    const double size = goal.object_size();
    worker = std::thread([this, id, estimate, size, p] {
      ids::ExplorationResult out;
      out.goal_id(id);
      try {
        const CentroidResult r = find_object_centroid(*hand, estimate, size, p);
        out.status(r.found ? ids::GoalStatus_Constants::SUCCEEDED : ids::GoalStatus_Constants::FAILED);
        out.message(r.message);
        out.centroid(msgs::to_point(r.centroid));
        for (const auto& point : r.contact_points) out.contact_points().push_back(msgs::to_point(point));
        out.table_height(r.table_height);
        out.attempts(static_cast<uint32_t>(r.attempts));
        context.diagnostics.count(r.found ? "goals/succeeded" : "goals/failed");
        PF_LOG(Info) << "goal " << id << ": " << (r.found ? "found" : "not found") << " after " << r.attempts
                     << " attempt(s), " << r.guarded_steps << " motions: " << r.message;
      } catch (const BehaviourStopped& stopped) {
        out.status(stopped.why() == BehaviourStopped::Why::kTimedOut ? ids::GoalStatus_Constants::TIMED_OUT
                                                                     : ids::GoalStatus_Constants::CANCELED);
        out.message(stopped.what());
        context.diagnostics.count(stopped.why() == BehaviourStopped::Why::kTimedOut ? "goals/timed_out"
                                                                                    : "goals/canceled");
        PF_LOG(Warn) << "goal " << id << " stopped: " << stopped.what();
      } catch (const std::exception& error) {
        out.status(ids::GoalStatus_Constants::FAILED);
        out.message(error.what());
        context.diagnostics.count("goals/failed");
      }
      const StampNs end = hand->last_stamp();
      out.header(msgs::make_header(end, "base"));
      out.duration(to_seconds(end - hand->goal_start()));
      // Hand the end back to the executor thread (watchdog, busy flag), then publish.
      context.executor.post([this, out] {
        context.executor.cancel(watchdog);
        publish_result(out);
        busy = false;
      });
    });
  }

  void on_cancel(const ids::ExplorationCancel& cancel) {
    if (busy.load() && cancel.goal_id() == active_goal) {
      hand->stop(BehaviourStopped::Why::kCancelled);
      context.diagnostics.count("goals/cancel_requested");
    } else {
      context.diagnostics.count("goals/cancel_unknown");
    }
  }
};

ExplorationService::ExplorationService(ServiceContext& context, const pb::ExplorationConfig& config)
    : impl_(std::make_unique<Impl>(context, config)) {
  Impl& s = *impl_;
  const auto& t = config.topics();
  s.result_pub = context.node.advertise<ids::ExplorationResult>(t.result(), qos::kCommand);
  s.feedback_pub = context.node.advertise<ids::ExplorationFeedback>(t.feedback(), qos::kCommand);
  s.hand = std::make_unique<DdsHand>(s.config, context.node.advertise<ids::ArmCommand>(t.arm_command(), qos::kCommand),
                                     context.node.advertise<ids::GripperCommand>(t.gripper_command(), qos::kCommand),
                                     s.feedback_pub);
  DdsHand* hand = s.hand.get();
  s.arm_sub = context.node.subscribe<ids::ArmState>(
      t.arm_state(), qos::kState, [hand](const ids::ArmState& m) { hand->on_arm_state(m); }, SubscribeOptions{1024});
  s.gripper_sub = context.node.subscribe<ids::GripperState>(
      t.gripper_state(), qos::kState, [hand](const ids::GripperState& m) { hand->on_gripper_state(m); },
      SubscribeOptions{1024});
  s.finger_sub = context.node.subscribe<ids::FingerState>(
      t.finger_state(), qos::kState, [hand](const ids::FingerState& m) { hand->on_finger_state(m); },
      SubscribeOptions{1024});
  s.goal_sub = context.node.subscribe<ids::ExplorationGoal>(t.goal(), qos::kCommand,
                                                            [&s](const ids::ExplorationGoal& g) { s.on_goal(g); });
  s.cancel_sub = context.node.subscribe<ids::ExplorationCancel>(
      t.cancel(), qos::kCommand, [&s](const ids::ExplorationCancel& c) { s.on_cancel(c); });
}

ExplorationService::~ExplorationService() = default;

}  // namespace proxfusion::exploration
