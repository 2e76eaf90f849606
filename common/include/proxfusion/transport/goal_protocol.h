#pragma once
// Long behaviours between services, like ROS 2 actions, written once: a client sends a goal with
// an id, the server acknowledges it (feedback ACCEPTED), reports progress (EXECUTING), and ends it
// with one result; the client may cancel it. Topics: <goal>, <feedback>, <result>, <cancel>, all
// reliable and volatile ("command" QoS), so a goal written before the server's reader has matched
// is lost: the client therefore sends a goal again until it hears of it.
//
//   GoalServer<Goal, Feedback, Result, Cancel> server(node, topics, {check, execute, interrupt, timeout});
//   GoalClient<Goal, Feedback, Result, Cancel> client(node, topics, {"coordinator", "exploration/default"});
//   GoalOutcome<Result> outcome = client.call(goal, 120.0);   // from a worker thread
//
// The four types are any IDL structs with these members (the project's CalibrationGoal/…,
// ExplorationGoal/…): Goal, Cancel: goal_id; Feedback: goal_id, status; Result: goal_id,
// status, message. Status values are proxfusion_msgs::msg::GoalStatus_Constants.
//
// Goal ids are "<client>/<session>/<n>": the session is a random 128-bit id drawn when the
// client starts, so a restarted client's goals are never taken for its predecessor's (the server
// replays the result of an id it has answered). A client that sees feedback of a goal with its
// own name and another session (its predecessor's, still running) cancels it.
//
// What the server does with each goal, and what the client makes of it:
//   id empty, or the handler's check() fails   REJECTED with the reason (not remembered)
//   id answered before (replay cache)          the remembered result again ("goals/repeated")
//   id of the goal running now                 ACCEPTED again (the client resends until heard)
//   another goal running                       BUSY (the client retries every resend period)
//   accepted                                   ACCEPTED, then execute() (worker or inline),
//                                              then the result, remembered
//   cancel of the running goal                 interrupt(kCancelled); execute() returns CANCELED
//   watchdog (timeout_s)                       interrupt(kTimedOut)
// Restart detection: the client watches the server instance's heartbeat (ServiceDiagnostics pid
// and uptime). A new pid, or an uptime that starts over, while a goal is out means the goal died
// with the old process: the client sends it again at once (same id: the new process has no
// memory of it) instead of waiting out its timeout.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>

#include "proxfusion/common/log.h"
#include "proxfusion/common/time.h"
#include "proxfusion/topics.h"
#include "proxfusion/transport/node.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion {

namespace goal_status = proxfusion_msgs::msg::GoalStatus_Constants;

struct GoalTopics {
  std::string goal, feedback, result, cancel;
};

/// Why a running goal is asked to stop.
enum class GoalStop { kNone, kCancelled, kTimedOut, kShutdown };

/// A random 128-bit id as 32 hex digits (from the kernel's random source).
std::string random_session_id();
/// The client and session parts of a goal id "<client>/<session>/<n>"; nothing for other ids.
struct GoalIdParts {
  std::string client, session;
};
std::optional<GoalIdParts> parse_goal_id(const std::string& goal_id);
/// Text of a GoalStatus_Constants value ("SUCCEEDED", ...).
const char* goal_status_name(uint8_t status);
/// Factor on the goals' wall-time budgets (the server's watchdog and the client's wait): 1, or
/// PROXFUSION_TIME_BUDGET_SCALE (1..100) for builds that run several times slower than release,
/// such as the sanitizers' (tools/sanitize.sh sets it). Another value is ignored (1), with a
/// warning; read once.
double time_budget_scale();

// ============================================================================ server

template <class Goal, class Feedback, class Result, class Cancel>
class GoalServer {
 public:
  /// What execute() gets besides the goal.
  class Context {
   public:
    const std::string& goal_id() const { return goal_id_; }
    /// Set (from the executor thread) when the goal is cancelled, times out or the server stops.
    GoalStop stop_requested() const { return stop_->load(); }
    /// Publishes progress; goal id and EXECUTING are filled in here.
    void feedback(Feedback feedback) const {
      feedback.goal_id(goal_id_);
      feedback.status(goal_status::EXECUTING);
      publisher_.publish(feedback);
    }

   private:
    friend class GoalServer;
    Context(std::string id, const Publisher<Feedback>& publisher, std::shared_ptr<std::atomic<GoalStop>> stop)
        : goal_id_(std::move(id)), publisher_(publisher), stop_(std::move(stop)) {}
    std::string goal_id_;
    Publisher<Feedback> publisher_;
    std::shared_ptr<std::atomic<GoalStop>> stop_;
  };

  struct Handlers {
    /// Empty when the goal can run; otherwise why not (the goal is REJECTED with it). Optional.
    std::function<std::string(const Goal&)> check;
    /// Does the work and returns the result: status, message and the goal's payload (goal_id is
    /// filled in here). An exception becomes FAILED with its text. Required.
    std::function<Result(const Goal&, Context&)> execute;
    /// Called on the executor thread when the running goal is asked to stop: wakes whatever
    /// execute() waits on. Optional (inline goals finish before anything can stop them).
    std::function<void(GoalStop)> interrupt;
    /// Seconds a goal may run before the watchdog stops it; <= 0 or unset: no watchdog.
    std::function<double(const Goal&)> timeout_s;
  };

  struct Options {
    /// true: execute() runs on a thread of the server's, one goal at a time (long behaviours).
    /// false: at once on the executor thread, in the goal's callback (quick state changes).
    bool on_worker_thread = true;
    size_t replay_depth = 256;  ///< results remembered for repeated goals
    size_t queue_depth = 64;    ///< goals and cancels held for the executor
    /// While a goal runs, EXECUTING feedback at least this often (s; <= 0: only the handler's),
    /// so that a client, a restarted one included, learns of a running goal within a period.
    double keepalive_period_s = 0.5;
  };

  GoalServer(Node& node, const GoalTopics& topics, Handlers handlers, Options options)
      : state_(std::make_shared<State>(node, std::move(handlers), options)) {
    State& s = *state_;
    s.feedback_pub = node.advertise<Feedback>(topics.feedback, qos::kCommand);
    s.result_pub = node.advertise<Result>(topics.result, qos::kCommand);
    std::weak_ptr<State> weak = state_;
    s.goal_sub = node.subscribe<Goal>(
        topics.goal, qos::kCommand,
        [weak](const Goal& goal) {
          if (auto s = weak.lock()) on_goal(s, goal);
        },
        SubscribeOptions{options.queue_depth});
    s.cancel_sub = node.subscribe<Cancel>(
        topics.cancel, qos::kCommand,
        [weak](const Cancel& cancel) {
          if (auto s = weak.lock()) on_cancel(*s, cancel);
        },
        SubscribeOptions{options.queue_depth});
  }
  GoalServer(Node& node, const GoalTopics& topics, Handlers handlers)
      : GoalServer(node, topics, std::move(handlers), Options{}) {}

  /// Stops a running goal (kShutdown) and waits for its thread; its result is not published.
  ~GoalServer() {
    State& s = *state_;
    s.goal_sub.reset();
    s.cancel_sub.reset();
    {
      std::lock_guard<std::mutex> lock(s.mutex);
      s.shutting_down = true;
    }
    if (s.running && s.handlers.interrupt) {
      s.stop->store(GoalStop::kShutdown);
      s.handlers.interrupt(GoalStop::kShutdown);
    }
    if (s.worker.joinable()) s.worker.join();
  }
  GoalServer(const GoalServer&) = delete;
  GoalServer& operator=(const GoalServer&) = delete;

  bool busy() const { return state_->running.load(); }

 private:
  struct State {
    State(Node& n, Handlers h, Options o) : node(n), handlers(std::move(h)), options(o) {}
    Node& node;
    Handlers handlers;
    Options options;
    Publisher<Feedback> feedback_pub;
    Publisher<Result> result_pub;
    Subscription goal_sub, cancel_sub;
    std::atomic<bool> running{false};
    std::string active_goal;  // executor thread only
    std::shared_ptr<std::atomic<GoalStop>> stop = std::make_shared<std::atomic<GoalStop>>(GoalStop::kNone);
    Executor::TimerId watchdog = 0, keepalive = 0;
    std::thread worker;
    std::mutex mutex;  // guards shutting_down against the worker's last post
    bool shutting_down = false;
    std::map<std::string, Result> answered;
    std::deque<std::string> answered_order;
  };

  static void count(State& s, const std::string& what) { s.node.diagnostics().count("goals/" + what); }

  static void remember_and_publish(State& s, const Result& result) {
    s.answered[result.goal_id()] = result;
    s.answered_order.push_back(result.goal_id());
    while (s.answered_order.size() > s.options.replay_depth) {
      s.answered.erase(s.answered_order.front());
      s.answered_order.pop_front();
    }
    s.result_pub.publish(result);
  }

  // Answers that are not remembered: the same id may come again and deserve another look.
  static void refuse(State& s, const Goal& goal, uint8_t status, const std::string& why) {
    count(s, status == goal_status::BUSY ? "busy" : "rejected");
    PF_LOG_THROTTLED(Warn, 2.0) << "goal '" << goal.goal_id() << "' " << goal_status_name(status) << ": " << why;
    Result result;
    result.goal_id(goal.goal_id());
    result.status(status);
    result.message(why);
    s.result_pub.publish(result);
  }

  static void acknowledge(State& s, const std::string& goal_id) {
    Feedback accepted;
    accepted.goal_id(goal_id);
    accepted.status(goal_status::ACCEPTED);
    s.feedback_pub.publish(accepted);
  }

  static Result run(State& s, const Goal& goal, Context& context) {
    Result result;
    try {
      result = s.handlers.execute(goal, context);
    } catch (const std::exception& error) {
      result = Result();
      result.status(goal_status::FAILED);
      result.message(error.what());
    }
    result.goal_id(goal.goal_id());
    count(s, std::string("ended/") + goal_status_name(result.status()));
    return result;
  }

  static void on_goal(const std::shared_ptr<State>& shared, const Goal& goal) {
    State& s = *shared;
    const std::string& id = goal.goal_id();
    if (id.empty()) return refuse(s, goal, goal_status::REJECTED, "goal without an id");
    if (const auto seen = s.answered.find(id); seen != s.answered.end()) {
      count(s, "repeated");
      s.result_pub.publish(seen->second);
      return;
    }
    if (s.running && id == s.active_goal) {
      count(s, "repeated");
      acknowledge(s, id);
      return;
    }
    if (s.running) return refuse(s, goal, goal_status::BUSY, "busy with goal " + s.active_goal);
    if (s.handlers.check) {
      if (const std::string why = s.handlers.check(goal); !why.empty()) {
        return refuse(s, goal, goal_status::REJECTED, why);
      }
    }
    count(s, "accepted");
    acknowledge(s, id);
    s.stop = std::make_shared<std::atomic<GoalStop>>(GoalStop::kNone);
    if (!s.options.on_worker_thread) {
      Context context(id, s.feedback_pub, s.stop);
      remember_and_publish(s, run(s, goal, context));
      return;
    }
    if (s.worker.joinable()) s.worker.join();  // the previous goal's thread has posted its end
    s.running = true;
    s.active_goal = id;
    std::weak_ptr<State> weak = shared;
    const double timeout = (s.handlers.timeout_s ? s.handlers.timeout_s(goal) : 0.0) * time_budget_scale();
    if (timeout > 0.0) {
      s.watchdog = s.node.executor().after(std::chrono::nanoseconds(from_seconds(timeout)), [weak, id] {
        auto s = weak.lock();
        if (!s || !s->running || s->active_goal != id) return;
        count(*s, "watchdog");
        request_stop(*s, GoalStop::kTimedOut);
      });
    }
    if (s.options.keepalive_period_s > 0.0) {
      s.keepalive =
          s.node.executor().every(std::chrono::nanoseconds(from_seconds(s.options.keepalive_period_s)), [weak, id] {
            auto s = weak.lock();
            if (!s || !s->running || s->active_goal != id) return;
            Feedback alive;
            alive.goal_id(id);
            alive.status(goal_status::EXECUTING);
            s->feedback_pub.publish(alive);
          });
    }
    s.worker = std::thread([weak, shared_state = &s, goal] {
      Context context(goal.goal_id(), shared_state->feedback_pub, shared_state->stop);
      Result result = run(*shared_state, goal, context);
      std::lock_guard<std::mutex> lock(shared_state->mutex);
      if (shared_state->shutting_down) return;
      // Hand the end back to the executor thread, which owns the goal bookkeeping.
      shared_state->node.executor().post([weak, result] {
        auto s = weak.lock();
        if (!s) return;
        s->node.executor().cancel(s->watchdog);
        s->node.executor().cancel(s->keepalive);
        remember_and_publish(*s, result);
        s->running = false;
      });
    });
  }

  static void request_stop(State& s, GoalStop why) {
    s.stop->store(why);
    if (s.handlers.interrupt) s.handlers.interrupt(why);
  }

  static void on_cancel(State& s, const Cancel& cancel) {
    if (s.running && cancel.goal_id() == s.active_goal) {
      count(s, "cancel_requested");
      request_stop(s, GoalStop::kCancelled);
    } else {
      count(s, "cancel_unknown");  // finished already, or never ours: nothing to do
    }
  }

  std::shared_ptr<State> state_;
};

// ============================================================================ client

template <class Result>
struct GoalOutcome {
  enum class Status {
    kResult,    ///< the server answered: see result (its status may still be FAILED etc.)
    kTimedOut,  ///< no result within the call's timeout (a cancel was sent)
    kNoServer,  ///< the server's reader never matched
  };
  Status status = Status::kNoServer;
  std::optional<Result> result;
  std::string goal_id;
  std::string message;      ///< what happened, for logs and reports
  int sends = 0;            ///< times the goal was written
  int server_restarts = 0;  ///< restarts of the server seen while the goal was out

  bool succeeded() const { return result && result->status() == goal_status::SUCCEEDED; }
};

/// Thrown by GoalClient::call() when the client is stopped (the service shuts down).
class GoalClientStopped : public std::runtime_error {
 public:
  GoalClientStopped() : std::runtime_error("goal client stopped") {}
};

struct GoalClientOptions {
  std::string client_name;      ///< first part of the goal ids ("coordinator")
  std::string server_instance;  ///< the server's heartbeat instance; empty: no restart detection
  std::string diagnostics_topic = topics::kDiagnostics;
  double resend_period_s = 2.0;   ///< a goal not heard of (or BUSY) is sent again this often
  double match_timeout_s = 60.0;  ///< how long call() waits for the server's reader to match
};

template <class Goal, class Feedback, class Result, class Cancel>
class GoalClient {
 public:
  using Outcome = GoalOutcome<Result>;

  GoalClient(Node& node, const GoalTopics& topics, GoalClientOptions options)
      : state_(std::make_shared<State>(node, std::move(options))) {
    State& s = *state_;
    s.session = random_session_id();
    s.goal_pub = node.advertise<Goal>(topics.goal, qos::kCommand);
    s.cancel_pub = node.advertise<Cancel>(topics.cancel, qos::kCommand);
    std::weak_ptr<State> weak = state_;
    s.result_sub = node.subscribe<Result>(
        topics.result, qos::kCommand,
        [weak](const Result& result) {
          if (auto s = weak.lock()) s->update([&] { s->results[result.goal_id()] = result; });
        },
        SubscribeOptions{256});
    s.feedback_sub = node.subscribe<Feedback>(
        topics.feedback, qos::kCommand,
        [weak](const Feedback& feedback) {
          if (auto s = weak.lock()) on_feedback(*s, feedback);
        },
        SubscribeOptions{256});
    if (!s.options.server_instance.empty()) {
      s.heartbeat_sub = node.subscribe<proxfusion_msgs::msg::ServiceDiagnostics>(
          s.options.diagnostics_topic, qos::kLatched,
          [weak](const proxfusion_msgs::msg::ServiceDiagnostics& beat) {
            auto s = weak.lock();
            if (!s || beat.instance() != s->options.server_instance) return;
            s->update([&] {
              if (s->incarnation && (beat.pid() != s->incarnation->pid || beat.uptime() + 1.0 < s->incarnation->uptime))
                ++s->server_restarts;
              s->incarnation = Incarnation{beat.pid(), beat.uptime()};
            });
          },
          SubscribeOptions{256});
    }
  }
  ~GoalClient() { stop(); }
  GoalClient(const GoalClient&) = delete;
  GoalClient& operator=(const GoalClient&) = delete;

  /// Sends `goal` under a fresh id and waits (on the calling thread, which must not be the
  /// node's executor thread) for its result, at most `timeout_s` seconds of wall time. Throws
  /// GoalClientStopped when stop() is called meanwhile.
  Outcome call(Goal goal, double timeout_s) {
    timeout_s *= time_budget_scale();
    State& s = *state_;
    Outcome outcome;
    outcome.goal_id = s.options.client_name + "/" + s.session + "/" + std::to_string(++s.counter);
    goal.goal_id(outcome.goal_id);
    const std::string& id = outcome.goal_id;
    const auto start = std::chrono::steady_clock::now();
    const auto deadline = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                      std::chrono::duration<double>(timeout_s));
    std::unique_lock<std::mutex> lock(s.mutex);
    // A goal written before the server's reader has matched is lost: wait for the match.
    const auto match_deadline =
        std::min(deadline, start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                       std::chrono::duration<double>(s.options.match_timeout_s)));
    while (s.goal_pub.matched_subscribers() == 0) {
      if (s.stopped) throw GoalClientStopped();
      if (std::chrono::steady_clock::now() >= match_deadline) {
        outcome.status = Outcome::Status::kNoServer;
        outcome.message = "no server listening on the goal topic (is it running?)";
        return outcome;
      }
      s.changed.wait_for(lock, std::chrono::milliseconds(20));
    }
    const auto resend_period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(s.options.resend_period_s));
    int restarts_seen = s.server_restarts;
    bool heard = false;
    auto next_send = std::chrono::steady_clock::now();
    while (true) {
      if (s.stopped) throw GoalClientStopped();
      if (auto it = s.results.find(id); it != s.results.end()) {
        Result result = it->second;
        s.results.erase(it);
        if (result.status() != goal_status::BUSY) {
          outcome.status = Outcome::Status::kResult;
          outcome.message = std::string(goal_status_name(result.status())) +
                            (result.message().empty() ? "" : ": " + result.message());
          outcome.result = std::move(result);
          return outcome;
        }
        // The server runs another goal (it bounds it by its own watchdog): try again later.
        heard = false;
        next_send = std::chrono::steady_clock::now() + resend_period;
      }
      if (s.heard.count(id) && !heard) heard = true;
      if (s.server_restarts != restarts_seen) {
        // The process that had the goal is gone; its successor never heard of it.
        outcome.server_restarts += s.server_restarts - restarts_seen;
        restarts_seen = s.server_restarts;
        s.heard.erase(id);
        heard = false;
        next_send = std::chrono::steady_clock::now();
        PF_LOG(Warn) << s.options.server_instance << " restarted while it had goal " << id << "; sending it again";
      }
      const auto now = std::chrono::steady_clock::now();
      if (now >= deadline) break;
      if (!heard && now >= next_send) {
        s.goal_pub.publish(goal);
        ++outcome.sends;
        next_send = now + resend_period;
      }
      s.changed.wait_until(lock, std::min(deadline, heard ? deadline : next_send));
    }
    Cancel cancel;
    cancel.goal_id(id);
    s.cancel_pub.publish(cancel);  // in case it is still at it
    s.heard.erase(id);
    outcome.status = Outcome::Status::kTimedOut;
    outcome.message = "no result within " + std::to_string(timeout_s) + " s (" +
                      (heard ? "the server accepted it" : "the server never acknowledged it") + ")";
    return outcome;
  }

  /// Blocks until no goal of an earlier session of this client has shown a sign of life for
  /// `quiet_s` seconds (each one seen is cancelled), at most `timeout_s`. A restarted client calls
  /// it before it moves anything, so that its predecessor's goal, still running on the server,
  /// cannot act on the world the new run sets up. Returns false on timeout. Throws
  /// GoalClientStopped when stopped.
  bool settle_predecessors(double quiet_s, double timeout_s) {
    State& s = *state_;
    const auto start = std::chrono::steady_clock::now();
    const auto quiet =
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(quiet_s));
    const auto deadline = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                      std::chrono::duration<double>(timeout_s));
    std::unique_lock<std::mutex> lock(s.mutex);
    while (true) {
      if (s.stopped) throw GoalClientStopped();
      const auto now = std::chrono::steady_clock::now();
      const auto last = std::max(start, s.last_predecessor_sign);
      if (now - last >= quiet) return true;
      if (now >= deadline) return false;
      s.changed.wait_until(lock, std::min(deadline, last + quiet));
    }
  }

  /// Asks the server to stop a goal of ours.
  void cancel(const std::string& goal_id) {
    Cancel cancel;
    cancel.goal_id(goal_id);
    state_->cancel_pub.publish(cancel);
  }

  /// Makes every call() throw GoalClientStopped; callable from any thread.
  void stop() {
    state_->update([&] { state_->stopped = true; });
  }

  /// The id part that changes with every start of this client.
  const std::string& session() const { return state_->session; }
  /// Goals of an earlier session of this client seen running and cancelled.
  int predecessor_goals_cancelled() const {
    std::lock_guard<std::mutex> lock(state_->mutex);
    return state_->predecessors_cancelled;
  }

 private:
  struct Incarnation {
    int32_t pid = 0;
    double uptime = 0.0;  // s
  };
  struct State {
    State(Node& n, GoalClientOptions o) : node(n), options(std::move(o)) {}
    template <class F>
    void update(F&& f) {
      {
        std::lock_guard<std::mutex> lock(mutex);
        f();
      }
      changed.notify_all();
    }
    Node& node;
    GoalClientOptions options;
    std::string session;
    uint64_t counter = 0;  // calls are made from one thread at a time
    Publisher<Goal> goal_pub;
    Publisher<Cancel> cancel_pub;
    Subscription result_sub, feedback_sub, heartbeat_sub;
    mutable std::mutex mutex;
    std::condition_variable changed;
    std::map<std::string, Result> results;
    std::set<std::string> heard;  // ids the server gave feedback on
    std::set<std::string> cancelled_predecessors;
    int predecessors_cancelled = 0;
    std::chrono::steady_clock::time_point last_predecessor_sign{};
    std::optional<Incarnation> incarnation;
    int server_restarts = 0;
    bool stopped = false;
  };

  static void on_feedback(State& s, const Feedback& feedback) {
    const auto parts = parse_goal_id(feedback.goal_id());
    const bool ours = parts && parts->client == s.options.client_name;
    if (ours && parts->session != s.session) {
      // A goal of this client's previous life is still running and nobody waits for it any more.
      // Cancelled on every sign of life (a cancel can be lost like a goal; the server ignores
      // repeats), logged once.
      bool first = false;
      s.update([&] {
        first = s.cancelled_predecessors.insert(feedback.goal_id()).second;
        if (first) ++s.predecessors_cancelled;
        s.last_predecessor_sign = std::chrono::steady_clock::now();
      });
      if (first) {
        PF_LOG(Warn) << "cancelling goal " << feedback.goal_id() << " of an earlier run of " << s.options.client_name;
      }
      Cancel cancel;
      cancel.goal_id(feedback.goal_id());
      s.cancel_pub.publish(cancel);
      return;
    }
    if (ours) s.update([&] { s.heard.insert(feedback.goal_id()); });
  }

  std::shared_ptr<State> state_;
};

}  // namespace proxfusion
