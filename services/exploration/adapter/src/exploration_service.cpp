#include "proxfusion/exploration/exploration_service.h"

#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "proxfusion/common/condition.h"
#include "proxfusion/common/log.h"
#include "proxfusion/exploration/behaviour.h"
#include "proxfusion/exploration/find_object_centroid.h"
#include "proxfusion/exploration/grasp_and_turn.h"
#include "proxfusion/exploration/handle_search.h"
#include "proxfusion/exploration/region_search.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/robot/gripper_model.h"
#include "proxfusion/transport/goal_protocol.h"
#include "proxfusion/transport/qos.h"
#include "touch_labels.h"

namespace proxfusion::exploration {

namespace ids = proxfusion_msgs::msg;

using Server =
    GoalServer<ids::ExplorationGoal, ids::ExplorationFeedback, ids::ExplorationResult, ids::ExplorationCancel>;
using GoalContext = Server::Context;

// The Hand over DDS. Callbacks (executor thread) store the robot's state; the behaviour (worker
// thread) waits on it.
class DdsHand : public Hand {
 public:
  DdsHand(const pb::ExplorationConfig& config, Publisher<ids::ArmCommand> arm, Publisher<ids::GripperCommand> gripper)
      : config_(config), arm_pub_(std::move(arm)), gripper_pub_(std::move(gripper)) {}

  // ---- fed by the executor thread
  void on_arm_state(const ids::ArmState& state) {
    board_.update([&] {
      arm_ = state;
      have_arm_ = true;
      if (goal_start_ == 0) goal_start_ = msgs::to_stamp(state.header().stamp());
    });
  }
  void on_gripper_state(const ids::GripperState& state) {
    board_.update([&] {
      gripper_state_ = state;
      have_gripper_ = true;
    });
  }
  void on_finger_state(const ids::FingerState& state) {
    board_.update([&] {
      fingers_.push_back(state);
      while (fingers_.size() > 256) fingers_.pop_front();
    });
  }
  /// Stops the running behaviour at its next wait.
  void stop(BehaviourStopped::Why why) {
    board_.update([&] { stop_ = why; });
    board_.stop();
  }
  /// The goal has ended: no more progress reports.
  void end_goal() {
    board_.update([&] { context_ = nullptr; });
  }
  /// A new goal: progress goes to `context`, waits run again.
  void start_goal(const GoalContext* context) {
    board_.update([&] {
      context_ = context;
      stop_.reset();
      goal_start_ = have_arm_ ? msgs::to_stamp(arm_.header().stamp()) : 0;
    });
    board_.resume();
  }

  // ---- the Hand, used by the worker thread
  MotionOutcome move_to(const Isometry3& X_BaseTool, double speed) override { return move(X_BaseTool, speed, false); }
  MotionOutcome guarded_move_to(const Isometry3& X_BaseTool, double speed) override {
    return move(X_BaseTool, speed, true);
  }
  MotionOutcome move(const Isometry3& X_BaseTool, double speed, bool guarded) {
    ids::ArmCommand command;
    const uint64_t id = next_id();
    command.command_id(id);
    command.target_tool_pose(msgs::to_pose(X_BaseTool));
    command.max_linear_speed(speed);
    command.stop_on_contact(guarded);
    publish_when_matched(arm_pub_, command, "the arm driver");
    std::unique_lock<std::mutex> lock(board_.mutex());
    wait(lock, config_.motion_timeout_s(), "the arm to finish a motion",
         [&] { return have_arm_ && arm_.last_command_id() == id && arm_.active_command_id() != id; });
    done_stamp_ = msgs::to_stamp(arm_.header().stamp());
    switch (arm_.last_result()) {
      case ids::ArmState_Constants::RESULT_SUCCEEDED:
        return MotionOutcome::kReached;
      case ids::ArmState_Constants::RESULT_COLLISION:
        return MotionOutcome::kCollision;
      case ids::ArmState_Constants::RESULT_CONTACT:
        return MotionOutcome::kContact;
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
    std::unique_lock<std::mutex> lock(board_.mutex());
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

  FingerReading fingers() override { return finger_samples(1).front(); }

  std::vector<FingerReading> finger_samples(int count) override {
    // The first samples taken at or after the end of the last motion: the readings are where the
    // hand now is.
    std::unique_lock<std::mutex> lock(board_.mutex());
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
    std::unique_lock<std::mutex> lock(board_.mutex());
    wait(lock, config_.motion_timeout_s(), "the arm's state", [&] { return have_arm_; });
    return msgs::to_eigen(arm_.tool_pose());
  }

  void report(const std::string& phase, int attempt) override {
    ids::ExplorationFeedback feedback;
    const GoalContext* context;
    {
      std::lock_guard<std::mutex> lock(board_.mutex());
      context = context_;
      feedback.header(arm_.header());
      feedback.tool_pose(arm_.tool_pose());
    }
    feedback.phase(phase);
    feedback.attempt(static_cast<uint32_t>(attempt));
    if (context) context->feedback(feedback);
  }

  StampNs last_stamp() {
    std::lock_guard<std::mutex> lock(board_.mutex());
    return msgs::to_stamp(arm_.header().stamp());
  }
  /// Robot time at the start of the current goal (its first arm state if none had come before).
  StampNs goal_start() {
    std::lock_guard<std::mutex> lock(board_.mutex());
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
    r.stamp = msgs::to_stamp(state.header().stamp());
    return r;
  }

  uint64_t next_id() {
    // Unique across restarts of this service (the arm may still report an older id).
    static std::atomic<uint64_t> counter{static_cast<uint64_t>(wall_now_ns())};
    return ++counter;
  }

  // A command written before the driver's reader is matched would never reach it (volatile QoS):
  // wait for the match first (matching changes nothing on the board, so it is polled).
  template <class T>
  void publish_when_matched(const Publisher<T>& publisher, const T& sample, const char* who) {
    {
      std::unique_lock<std::mutex> lock(board_.mutex());
      wait(
          lock, config_.motion_timeout_s(), (std::string("a listening ") + who).c_str(),
          [&] { return publisher.matched_subscribers() > 0; }, std::chrono::milliseconds(20));
    }
    publisher.publish(sample);
  }

  // Throws BehaviourStopped when the goal is stopped or the robot does not answer in time.
  template <class Ready>
  void wait(std::unique_lock<std::mutex>& lock, double timeout_s, const char* what, Ready ready,
            std::chrono::milliseconds poll = std::chrono::milliseconds(0)) {
    // The waits are wall time, sized for the release build: scaled like the goals' budgets.
    switch (board_.wait(lock, timeout_s * time_budget_scale(), ready, poll)) {
      case Condition::Wait::kReady:
        if (!stop_) return;
        [[fallthrough]];
      case Condition::Wait::kStopped: {
        const auto why = stop_.value_or(BehaviourStopped::Why::kShutdown);
        throw BehaviourStopped(why, why == BehaviourStopped::Why::kCancelled  ? "cancelled"
                                    : why == BehaviourStopped::Why::kTimedOut ? "the goal's time ran out"
                                                                              : "stopped");
      }
      case Condition::Wait::kTimedOut:
        throw BehaviourStopped(BehaviourStopped::Why::kTimedOut, std::string("timed out waiting for ") + what);
    }
  }

  const pb::ExplorationConfig& config_;
  Publisher<ids::ArmCommand> arm_pub_;
  Publisher<ids::GripperCommand> gripper_pub_;
  Condition board_;
  ids::ArmState arm_;
  ids::GripperState gripper_state_;
  bool have_arm_ = false, have_gripper_ = false;
  std::deque<ids::FingerState> fingers_;
  StampNs done_stamp_ = 0;
  std::optional<BehaviourStopped::Why> stop_;
  const GoalContext* context_ = nullptr;
  StampNs goal_start_ = 0;
};

namespace {

BehaviourRequest to_request(const ids::ExplorationGoal& goal) {
  BehaviourRequest r;
  r.behaviour = goal.behavior();
  r.estimate = msgs::to_eigen(goal.estimate());
  r.object_size = goal.object_size();
  r.search_radius = goal.search_radius();
  r.region_min = msgs::to_eigen(goal.region_min());
  r.region_max = msgs::to_eigen(goal.region_max());
  for (const auto& p : goal.parameters()) r.parameters[p.name()] = p.value();
  return r;
}

void fill_result(const BehaviourOutcome& o, ids::ExplorationResult* out) {
  out->status(o.succeeded ? goal_status::SUCCEEDED : goal_status::FAILED);
  out->message(o.message);
  out->attempts(static_cast<uint32_t>(o.attempts));
  for (const auto& [name, point] : o.points) {
    ids::NamedPoint named;
    named.name(name);
    named.point(msgs::to_point(point));
    out->points().push_back(named);
  }
  for (const auto& [name, value] : o.values) {
    ids::NamedValue named;
    named.name(name);
    named.value(value);
    out->values().push_back(named);
  }
  for (const auto& p : o.contact_points) out->contact_points().push_back(msgs::to_point(p));
  for (const auto& p : o.scan) {
    ids::ScanPoint point;
    point.point(msgs::to_point(p.p_Base));
    point.finger(static_cast<uint8_t>(p.finger));
    point.sensor(static_cast<uint8_t>(p.sensor));
    point.stamp(msgs::to_time(p.stamp));
    out->scan().push_back(point);
  }
  for (const auto& f : o.objects) {
    ids::FoundObject object;
    object.label(f.label);
    object.confidence(f.confidence);
    object.pose(msgs::to_pose(f.X_BaseModel));
    object.centre(msgs::to_point(f.centre));
    object.extent(msgs::to_vector3(f.extent));
    object.top(f.top);
    for (const auto& p : f.points) object.points().push_back(msgs::to_point(p));
    out->objects().push_back(object);
  }
}

}  // namespace

struct ExplorationService::Impl {
  ServiceContext& context;
  pb::ExplorationConfig config;
  BehaviourRegistry registry;
  std::unique_ptr<DdsHand> hand;
  std::unique_ptr<Server> server;
  Subscription arm_sub, gripper_sub, finger_sub;

  Impl(ServiceContext& ctx, const pb::ExplorationConfig& cfg) : context(ctx), config(cfg) {
    // The behaviours this service runs. A new one is its class in core and one line here.
    registry.add(std::make_unique<FindObjectCentroidBehaviour>(centroid_parameters(config)));
    registry.add(std::make_unique<FindHandleBehaviour>(handle_search_parameters(config)));
    registry.add(std::make_unique<ScanObjectBehaviour>(handle_search_parameters(config)));
    registry.add(std::make_unique<GraspAndTurnBehaviour>(grasp_parameters(config)));
    registry.add(std::make_unique<SearchRegionBehaviour>(
        region_search_parameters(config),
        make_touch_recogniser(config, directory_of(context.config_path), context.diagnostics)));
  }

  ~Impl() {
    server.reset();  // stops and joins a running goal while the hand still exists
  }

  ids::ExplorationResult execute(const ids::ExplorationGoal& goal, GoalContext& goal_context) {
    const BehaviourRequest request = to_request(goal);
    const Behaviour& behaviour = *registry.find(request.behaviour);  // checked before
    hand->start_goal(&goal_context);
    ids::ExplorationResult out;
    out.behavior(request.behaviour);
    try {
      const BehaviourOutcome outcome = behaviour.run(*hand, request);
      fill_result(outcome, &out);
      PF_LOG(Info) << request.behaviour << " " << goal.goal_id() << ": " << (outcome.succeeded ? "succeeded" : "failed")
                   << " after " << outcome.attempts << " attempt(s), " << outcome.motions
                   << " motions: " << outcome.message;
    } catch (const BehaviourStopped& stopped) {
      out.status(stopped.why() == BehaviourStopped::Why::kTimedOut ? goal_status::TIMED_OUT : goal_status::CANCELED);
      out.message(stopped.what());
      PF_LOG(Warn) << request.behaviour << " " << goal.goal_id() << " stopped: " << stopped.what();
    }
    hand->end_goal();
    const StampNs end = hand->last_stamp();
    out.header(msgs::make_header(end, "base"));
    out.duration(to_seconds(end - hand->goal_start()));
    return out;
  }
};

ExplorationService::ExplorationService(ServiceContext& context, const pb::ExplorationConfig& config)
    : impl_(std::make_unique<Impl>(context, config)) {
  Impl& s = *impl_;
  const auto& t = config.topics();
  s.hand = std::make_unique<DdsHand>(s.config, context.node.advertise<ids::ArmCommand>(t.arm_command(), qos::kCommand),
                                     context.node.advertise<ids::GripperCommand>(t.gripper_command(), qos::kCommand));
  DdsHand* hand = s.hand.get();
  s.arm_sub = context.node.subscribe<ids::ArmState>(
      t.arm_state(), qos::kState, [hand](const ids::ArmState& m) { hand->on_arm_state(m); }, SubscribeOptions{1024});
  s.gripper_sub = context.node.subscribe<ids::GripperState>(
      t.gripper_state(), qos::kState, [hand](const ids::GripperState& m) { hand->on_gripper_state(m); },
      SubscribeOptions{1024});
  s.finger_sub = context.node.subscribe<ids::FingerState>(
      t.finger_state(), qos::kState, [hand](const ids::FingerState& m) { hand->on_finger_state(m); },
      SubscribeOptions{1024});
  Server::Handlers handlers;
  handlers.check = [&s](const ids::ExplorationGoal& goal) { return check_request(s.registry, to_request(goal)); };
  handlers.execute = [&s](const ids::ExplorationGoal& goal, GoalContext& goal_context) {
    return s.execute(goal, goal_context);
  };
  handlers.interrupt = [hand](GoalStop why) {
    hand->stop(why == GoalStop::kCancelled  ? BehaviourStopped::Why::kCancelled
               : why == GoalStop::kTimedOut ? BehaviourStopped::Why::kTimedOut
                                            : BehaviourStopped::Why::kShutdown);
  };
  handlers.timeout_s = [&s](const ids::ExplorationGoal& goal) {
    return goal.timeout() > 0 ? goal.timeout() : s.config.goal_timeout_s();
  };
  s.server = std::make_unique<Server>(context.node, GoalTopics{t.goal(), t.feedback(), t.result(), t.cancel()},
                                      std::move(handlers), Server::Options{});
}

ExplorationService::~ExplorationService() = default;

}  // namespace proxfusion::exploration
