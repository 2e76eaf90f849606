// The goal protocol on the in-process transport: replay of a repeated goal, a busy server, cancel,
// the watchdog, a server killed mid-goal and restarted, a client that gives up, and a restarted
// client whose goals are never mistaken for its predecessor's.
#include "proxfusion/transport/goal_protocol.h"

#include <gtest/gtest.h>

#include <condition_variable>
#include <future>

#include "proxfusion/transport/fake_node.h"

namespace proxfusion {
namespace {

using namespace std::chrono_literals;
namespace ids = proxfusion_msgs::msg;
using Server =
    GoalServer<ids::CalibrationGoal, ids::CalibrationFeedback, ids::CalibrationResult, ids::CalibrationCancel>;
using Client =
    GoalClient<ids::CalibrationGoal, ids::CalibrationFeedback, ids::CalibrationResult, ids::CalibrationCancel>;
using Outcome = Client::Outcome;

const GoalTopics kTopics{"rt/t/goal", "rt/t/feedback", "rt/t/result", "rt/t/cancel"};

// One bus, and a node with its own executor thread per party (a service, the test, a client).
struct Party {
  Party(FakeBus& bus) : node(bus, executor, diagnostics), thread([this] { executor.spin(); }) {}
  ~Party() {
    executor.stop();
    thread.join();
  }
  // Runs `f` on the party's executor thread and waits for it.
  template <class F>
  void on_executor(F&& f) {
    std::promise<void> done;
    executor.post([&] {
      f();
      done.set_value();
    });
    done.get_future().wait();
  }
  Executor executor;
  Diagnostics diagnostics;
  FakeNode node;
  std::thread thread;
};

// A goal body the test releases by hand, or that ends when interrupted.
struct Gate {
  std::mutex mutex;
  std::condition_variable changed;
  bool open = false;
  GoalStop stopped = GoalStop::kNone;
  int started = 0;

  ids::CalibrationResult wait_then_succeed(const ids::CalibrationGoal& goal) {
    std::unique_lock<std::mutex> lock(mutex);
    ++started;
    changed.notify_all();
    changed.wait(lock, [&] { return open || stopped != GoalStop::kNone; });
    ids::CalibrationResult result;
    if (stopped == GoalStop::kCancelled) {
      result.status(goal_status::CANCELED);
    } else if (stopped == GoalStop::kTimedOut) {
      result.status(goal_status::TIMED_OUT);
    } else {
      result.status(goal_status::SUCCEEDED);
      result.pair_count(goal.command());
    }
    return result;
  }
  void interrupt(GoalStop why) {
    std::lock_guard<std::mutex> lock(mutex);
    stopped = why;
    changed.notify_all();
  }
  void release() {
    std::lock_guard<std::mutex> lock(mutex);
    open = true;
    changed.notify_all();
  }
  bool wait_started(int n) {
    std::unique_lock<std::mutex> lock(mutex);
    return changed.wait_for(lock, 5s, [&] { return started >= n; });
  }
};

Server::Handlers gated(Gate& gate, double timeout_s = 0.0) {
  Server::Handlers h;
  h.execute = [&gate](const ids::CalibrationGoal& goal, Server::Context&) { return gate.wait_then_succeed(goal); };
  h.interrupt = [&gate](GoalStop why) { gate.interrupt(why); };
  h.timeout_s = [timeout_s](const ids::CalibrationGoal&) { return timeout_s; };
  return h;
}

// Polls `done` until it holds or `timeout` passes (every party spins its own executor thread).
template <class Done>
bool eventually(Done done, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

GoalClientOptions client_options(const std::string& server_instance = "", const std::string& name = "tester") {
  GoalClientOptions o;
  o.client_name = name;
  o.server_instance = server_instance;
  o.resend_period_s = 0.2;
  o.match_timeout_s = 2.0;
  return o;
}

ids::CalibrationGoal goal_with(uint8_t command) {
  ids::CalibrationGoal goal;
  goal.command(command);
  return goal;
}

TEST(GoalProtocol, ARepeatedGoalIsAnsweredFromReplayWithoutRunningAgain) {
  FakeBus bus;
  Party service(bus), test(bus);
  int executed = 0;
  Server::Handlers h;
  h.execute = [&](const ids::CalibrationGoal&, Server::Context&) {
    ++executed;
    ids::CalibrationResult r;
    r.status(goal_status::SUCCEEDED);
    r.pair_count(static_cast<uint32_t>(executed));
    return r;
  };
  Server::Options inline_options;
  inline_options.on_worker_thread = false;
  std::unique_ptr<Server> server;
  service.on_executor([&] { server = std::make_unique<Server>(service.node, kTopics, h, inline_options); });
  std::vector<ids::CalibrationResult> results;
  std::mutex mutex;
  Subscription sub =
      test.node.subscribe<ids::CalibrationResult>(kTopics.result, qos::kCommand, [&](const ids::CalibrationResult& r) {
        std::lock_guard<std::mutex> lock(mutex);
        results.push_back(r);
      });
  auto goals = test.node.advertise<ids::CalibrationGoal>(kTopics.goal, qos::kCommand);
  ids::CalibrationGoal goal;
  goal.goal_id("tester/s/1");
  goals.publish(goal);
  goals.publish(goal);
  ASSERT_TRUE(eventually(
      [&] {
        std::lock_guard<std::mutex> lock(mutex);
        return results.size() == 2;
      },
      2s));
  EXPECT_EQ(executed, 1);
  EXPECT_EQ(results[0].pair_count(), 1u);
  EXPECT_EQ(results[1].pair_count(), 1u) << "the replayed result is the first one";
  EXPECT_EQ(service.diagnostics.value("goals/repeated"), 1u);
  service.on_executor([&] { server.reset(); });
}

TEST(GoalProtocol, AGoalWithoutAnIdOrFailingTheCheckIsRejectedWithTheReason) {
  FakeBus bus;
  Party service(bus), client_party(bus);
  Server::Handlers h;
  h.check = [](const ids::CalibrationGoal& g) { return g.command() == 9 ? std::string("command 9 is unknown") : ""; };
  h.execute = [](const ids::CalibrationGoal&, Server::Context&) {
    ids::CalibrationResult r;
    r.status(goal_status::SUCCEEDED);
    return r;
  };
  std::unique_ptr<Server> server;
  service.on_executor([&] { server = std::make_unique<Server>(service.node, kTopics, h, Server::Options{}); });
  Client client(client_party.node, kTopics, client_options());
  const Outcome rejected = client.call(goal_with(9), 5.0);
  ASSERT_EQ(rejected.status, Outcome::Status::kResult) << rejected.message;
  EXPECT_EQ(rejected.result->status(), goal_status::REJECTED);
  EXPECT_EQ(rejected.result->message(), "command 9 is unknown");
  const Outcome ok = client.call(goal_with(1), 5.0);
  EXPECT_TRUE(ok.succeeded()) << ok.message;
  EXPECT_NE(ok.goal_id, rejected.goal_id);
  service.on_executor([&] { server.reset(); });
}

TEST(GoalProtocol, ABusyServerAnswersBusyAndTheClientRunsItsGoalOnceTheFirstEnds) {
  FakeBus bus;
  Party service(bus), first_party(bus), second_party(bus);
  Gate gate;
  std::unique_ptr<Server> server;
  service.on_executor(
      [&] { server = std::make_unique<Server>(service.node, kTopics, gated(gate), Server::Options{}); });
  Client first(first_party.node, kTopics, client_options());
  Client second(second_party.node, kTopics, client_options("", "other"));
  auto first_call = std::async(std::launch::async, [&] { return first.call(goal_with(1), 10.0); });
  ASSERT_TRUE(gate.wait_started(1));
  auto second_call = std::async(std::launch::async, [&] { return second.call(goal_with(2), 10.0); });
  ASSERT_TRUE(eventually([&] { return service.diagnostics.value("goals/busy") >= 2; }, 5s));
  gate.release();
  const Outcome a = first_call.get(), b = second_call.get();
  EXPECT_TRUE(a.succeeded()) << a.message;
  ASSERT_TRUE(b.succeeded()) << b.message;
  EXPECT_EQ(b.result->pair_count(), 2u);
  EXPECT_GE(b.sends, 3) << "sent, answered BUSY at least twice, sent again";
  service.on_executor([&] { server.reset(); });
}

TEST(GoalProtocol, ACancelledGoalEndsCanceled) {
  FakeBus bus;
  Party service(bus), client_party(bus);
  Gate gate;
  std::unique_ptr<Server> server;
  service.on_executor(
      [&] { server = std::make_unique<Server>(service.node, kTopics, gated(gate), Server::Options{}); });
  Client client(client_party.node, kTopics, client_options());
  auto call = std::async(std::launch::async, [&] { return client.call(goal_with(1), 10.0); });
  ASSERT_TRUE(gate.wait_started(1));
  ASSERT_TRUE(eventually([&] { return service.diagnostics.value("goals/accepted") == 1; }, 2s));
  client.cancel("tester/" + client.session() + "/1");
  const Outcome o = call.get();
  ASSERT_EQ(o.status, Outcome::Status::kResult) << o.message;
  EXPECT_EQ(o.result->status(), goal_status::CANCELED);
  EXPECT_EQ(gate.stopped, GoalStop::kCancelled);
  service.on_executor([&] { server.reset(); });
}

TEST(GoalProtocol, TheWatchdogStopsAGoalThatRunsTooLong) {
  FakeBus bus;
  Party service(bus), client_party(bus);
  Gate gate;
  std::unique_ptr<Server> server;
  service.on_executor(
      [&] { server = std::make_unique<Server>(service.node, kTopics, gated(gate, 0.3), Server::Options{}); });
  Client client(client_party.node, kTopics, client_options());
  const Outcome o = client.call(goal_with(1), 10.0);
  ASSERT_EQ(o.status, Outcome::Status::kResult) << o.message;
  EXPECT_EQ(o.result->status(), goal_status::TIMED_OUT);
  EXPECT_EQ(service.diagnostics.value("goals/watchdog"), 1u);
  service.on_executor([&] { server.reset(); });
}

TEST(GoalProtocol, AServerKilledMidGoalAndRestartedGetsTheGoalAgain) {
  FakeBus bus;
  auto service = std::make_unique<Party>(bus);
  Party client_party(bus), heart(bus);
  auto beats = heart.node.advertise<ids::ServiceDiagnostics>(topics::kDiagnostics, qos::kLatched);
  const auto beat = [&](int32_t pid, double uptime) {
    ids::ServiceDiagnostics d;
    d.instance("calibration/default");
    d.pid(pid);
    d.uptime(uptime);
    beats.publish(d);
  };
  beat(100, 50.0);
  Gate first_life;
  std::unique_ptr<Server> server;
  service->on_executor(
      [&] { server = std::make_unique<Server>(service->node, kTopics, gated(first_life), Server::Options{}); });
  Client client(client_party.node, kTopics, client_options("calibration/default"));
  auto call = std::async(std::launch::async, [&] { return client.call(goal_with(4), 20.0); });
  ASSERT_TRUE(first_life.wait_started(1));
  // The process dies: its server is gone without a result (a kill publishes nothing).
  service->on_executor([&] {
    first_life.interrupt(GoalStop::kShutdown);
    server.reset();
  });
  service.reset();
  // Its successor: a new pid in the heartbeat, and a server that knows nothing of the goal.
  auto successor = std::make_unique<Party>(bus);
  Server::Handlers h;
  int executed = 0;
  h.execute = [&](const ids::CalibrationGoal& g, Server::Context&) {
    ++executed;
    ids::CalibrationResult r;
    r.status(goal_status::SUCCEEDED);
    r.pair_count(g.command());
    return r;
  };
  successor->on_executor([&] { server = std::make_unique<Server>(successor->node, kTopics, h, Server::Options{}); });
  beat(200, 0.5);
  const Outcome o = call.get();
  ASSERT_TRUE(o.succeeded()) << o.message;
  EXPECT_EQ(o.result->pair_count(), 4u);
  EXPECT_EQ(o.server_restarts, 1);
  EXPECT_EQ(executed, 1);
  successor->on_executor([&] { server.reset(); });
}

TEST(GoalProtocol, AClientGivesUpAfterItsTimeoutWithAClearStatusAndCancels) {
  FakeBus bus;
  Party service(bus), client_party(bus);
  Gate gate;  // never released
  std::unique_ptr<Server> server;
  service.on_executor(
      [&] { server = std::make_unique<Server>(service.node, kTopics, gated(gate), Server::Options{}); });
  Client client(client_party.node, kTopics, client_options());
  const auto start = std::chrono::steady_clock::now();
  const Outcome o = client.call(goal_with(1), 0.5);
  EXPECT_GE(std::chrono::steady_clock::now() - start, 500ms);
  EXPECT_EQ(o.status, Outcome::Status::kTimedOut);
  EXPECT_FALSE(o.result);
  EXPECT_NE(o.message.find("accepted"), std::string::npos) << o.message;
  // The cancel it sent on giving up stops the server's goal.
  ASSERT_TRUE(eventually([&] { return gate.stopped == GoalStop::kCancelled; }, 2s));
  service.on_executor([&] { server.reset(); });
}

TEST(GoalProtocol, WithNoServerTheCallSaysSo) {
  FakeBus bus;
  Party client_party(bus);
  Client client(client_party.node, kTopics, client_options());
  const Outcome o = client.call(goal_with(1), 0.3);
  EXPECT_EQ(o.status, Outcome::Status::kNoServer);
  EXPECT_EQ(o.sends, 0);
}

TEST(GoalProtocol, ARestartedClientIsANewClientAndCancelsItsPredecessorsGoal) {
  FakeBus bus;
  Party service(bus);
  Gate gate;
  Server::Handlers h = gated(gate);
  // The predecessor's goal (command 1) runs until cancelled, reporting progress as a behaviour
  // does; the successor's (command 2) succeeds at once.
  h.execute = [&gate](const ids::CalibrationGoal& goal, Server::Context& context) {
    if (goal.command() == 2) {
      ids::CalibrationResult r;
      r.status(goal_status::SUCCEEDED);
      r.pair_count(2);
      return r;
    }
    std::atomic<bool> done{false};
    std::thread reporter([&] {
      while (!done) {
        context.feedback(ids::CalibrationFeedback());
        std::this_thread::sleep_for(50ms);
      }
    });
    auto result = gate.wait_then_succeed(goal);
    done = true;
    reporter.join();
    return result;
  };
  std::unique_ptr<Server> server;
  service.on_executor([&] { server = std::make_unique<Server>(service.node, kTopics, h, Server::Options{}); });
  std::string predecessor_session;
  {
    auto first_life = std::make_unique<Party>(bus);
    auto predecessor = std::make_unique<Client>(first_life->node, kTopics, client_options());
    predecessor_session = predecessor->session();
    std::thread lost([&] {
      try {
        predecessor->call(goal_with(1), 30.0);
      } catch (const GoalClientStopped&) {
      }
    });
    ASSERT_TRUE(gate.wait_started(1));
    predecessor->stop();  // the client process dies with its goal still running
    lost.join();
    predecessor.reset();
  }
  Party second_life(bus);
  Client successor(second_life.node, kTopics, client_options());
  EXPECT_NE(successor.session(), predecessor_session);
  // Before it acts, the successor waits until the predecessor's goal has gone quiet: the
  // server's keepalive feedback shows it, the successor cancels it, and it ends.
  const auto settle_start = std::chrono::steady_clock::now();
  ASSERT_TRUE(successor.settle_predecessors(0.3, 5.0));
  EXPECT_EQ(gate.stopped, GoalStop::kCancelled) << "settled only once the old goal was stopped";
  EXPECT_LT(std::chrono::steady_clock::now() - settle_start, 3s);
  const Outcome o = successor.call(goal_with(2), 10.0);
  ASSERT_TRUE(o.succeeded()) << o.message;
  EXPECT_EQ(o.result->pair_count(), 2u) << "the successor got its own goal's result";
  EXPECT_EQ(successor.predecessor_goals_cancelled(), 1);
  EXPECT_EQ(gate.stopped, GoalStop::kCancelled);
  service.on_executor([&] { server.reset(); });
}

TEST(GoalIds, PartsAndSessionsAreUnique) {
  const auto parts = parse_goal_id("coordinator/abc/7");
  ASSERT_TRUE(parts);
  EXPECT_EQ(parts->client, "coordinator");
  EXPECT_EQ(parts->session, "abc");
  EXPECT_FALSE(parse_goal_id("coordinator-find-3"));
  EXPECT_FALSE(parse_goal_id("/a/1"));
  EXPECT_NE(random_session_id(), random_session_id());
  EXPECT_EQ(random_session_id().size(), 32u);
}

}  // namespace
}  // namespace proxfusion
