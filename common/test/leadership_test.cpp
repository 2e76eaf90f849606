// The active/standby election: the rule alone on a made-up clock (LeaderElection), then replicas
// on the in-process transport, each with its own executor thread (Leadership).
#include "proxfusion/transport/leadership.h"

#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <thread>

#include "proxfusion/msgs/convert.h"
#include "proxfusion/topics.h"
#include "proxfusion/transport/fake_node.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion {
namespace {

using namespace std::chrono_literals;
using Decision = LeaderElection::Decision;

constexpr StampNs kSecond = 1'000'000'000;

ElectionOptions options(double lease_s = 1.0, double claim_after_s = 2.0) {
  ElectionOptions o;
  o.lease_s = lease_s;
  o.claim_after_s = claim_after_s;
  return o;
}

TEST(LeaderElection, ALoneReplicaBecomesActiveOnlyAfterItsClaimDelay) {
  LeaderElection a("a", 100, 0, options());
  EXPECT_EQ(a.decide(kSecond), Decision::kStayStandby);
  EXPECT_EQ(a.leader(), "");
  EXPECT_EQ(a.decide(2 * kSecond), Decision::kBecomeActive);
  EXPECT_TRUE(a.active());
  EXPECT_EQ(a.leader(), "a");
  EXPECT_EQ(a.decide(3 * kSecond), Decision::kStayActive);
}

TEST(LeaderElection, AStandbyWaitsWhileTheActiveIsHeardAndTakesOverOnceItsLeaseRunsOut) {
  LeaderElection b("b", 200, 0, options());
  b.heard("a", 100, /*active=*/true, false, kSecond);
  EXPECT_EQ(b.decide(3 * kSecond / 2), Decision::kStayStandby);  // a's lease still runs
  EXPECT_EQ(b.leader(), "a");
  b.heard("a", 100, true, false, 2 * kSecond);
  EXPECT_EQ(b.decide(2 * kSecond + kSecond / 2), Decision::kStayStandby);
  EXPECT_EQ(b.decide(3 * kSecond + 1), Decision::kBecomeActive);  // nothing from a for > 1 s
  EXPECT_EQ(b.alive_peers(), 0u);
}

TEST(LeaderElection, ALeavingActiveHandsOverAtOnce) {
  LeaderElection b("b", 200, 0, options());
  b.heard("a", 100, true, false, 3 * kSecond);
  EXPECT_EQ(b.decide(3 * kSecond), Decision::kStayStandby);
  b.heard("a", 100, true, /*leaving=*/true, 3 * kSecond + 1);
  EXPECT_EQ(b.decide(3 * kSecond + 2), Decision::kBecomeActive);
}

TEST(LeaderElection, WithoutAnActiveTheOldestStandbyClaimsAndTheYoungerWaits) {
  LeaderElection older("older", 100, 0, options()), younger("younger", 200, 0, options());
  for (StampNs t = 0; t <= 3 * kSecond; t += kSecond / 10) {
    older.heard("younger", 200, younger.active(), false, t);
    younger.heard("older", 100, older.active(), false, t);
    older.decide(t);
    younger.decide(t);
  }
  EXPECT_TRUE(older.active());
  EXPECT_FALSE(younger.active());
  EXPECT_EQ(younger.leader(), "older");
}

TEST(LeaderElection, ARestartedReplicaRejoinsAsStandbyAndDoesNotPreemptTheOneThatTookOver) {
  // b took over from a; a comes back with a new (later) rank.
  LeaderElection a2("a", 300, 10 * kSecond, options());
  for (StampNs t = 10 * kSecond; t <= 13 * kSecond; t += kSecond / 10) {
    a2.heard("b", 200, true, false, t);
    EXPECT_EQ(a2.decide(t), Decision::kStayStandby);  // also past its claim delay
  }
  EXPECT_EQ(a2.leader(), "b");
  LeaderElection b("b", 200, 0, options());
  b.decide(2 * kSecond);
  ASSERT_TRUE(b.active());
  b.heard("a", 300, false, false, 13 * kSecond);
  EXPECT_EQ(b.decide(13 * kSecond), Decision::kStayActive);
}

TEST(LeaderElection, OfTwoActiveReplicasTheLaterRankedStepsDown) {
  LeaderElection a("a", 100, 0, options()), b("b", 200, 0, options());
  a.decide(2 * kSecond);
  b.decide(2 * kSecond);  // neither had heard the other: both active
  ASSERT_TRUE(a.active());
  ASSERT_TRUE(b.active());
  a.heard("b", 200, true, false, 2 * kSecond);
  b.heard("a", 100, true, false, 2 * kSecond);
  EXPECT_EQ(a.decide(2 * kSecond), Decision::kStayActive);
  EXPECT_EQ(b.decide(2 * kSecond), Decision::kStepDown);
  EXPECT_FALSE(b.active());
  EXPECT_EQ(b.leader(), "a");
}

TEST(LeaderElection, EqualRanksAreOrderedByName) {
  LeaderElection a("host/1", 100, 0, options()), b("host/2", 100, 0, options());
  a.heard("host/2", 100, false, false, 2 * kSecond);
  b.heard("host/1", 100, false, false, 2 * kSecond);
  EXPECT_EQ(a.decide(2 * kSecond), Decision::kBecomeActive);
  EXPECT_EQ(b.decide(2 * kSecond), Decision::kStayStandby);
}

TEST(LeaderElection, ItsOwnAnnouncementsAreNotAPeer) {
  LeaderElection a("a", 100, 0, options());
  a.heard("a", 100, true, false, kSecond);
  EXPECT_EQ(a.decide(2 * kSecond), Decision::kBecomeActive);
  EXPECT_EQ(a.alive_peers(), 0u);
}

TEST(LeaderElection, MembersAreTheAliveReplicasInRankOrderTheSameListForEach) {
  LeaderElection a("a", 300, 0, options()), b("b", 100, 0, options()), c("c", 200, 0, options());
  for (LeaderElection* e : {&a, &b, &c}) {
    for (LeaderElection* other : {&a, &b, &c})
      if (other != e) e->heard(other->self(), other->rank(), false, false, kSecond);
    e->decide(kSecond);
  }
  const std::vector<std::string> order = {"b", "c", "a"};
  EXPECT_EQ(a.members(), order);
  EXPECT_EQ(b.members(), order);
  EXPECT_EQ(a.slot(), 2u);
  EXPECT_EQ(b.slot(), 0u);
  EXPECT_EQ(c.slot(), 1u);
  a.decide(3 * kSecond);  // the others' lease ran out
  EXPECT_EQ(a.members(), std::vector<std::string>{"a"});
  EXPECT_EQ(a.slot(), 0u);
}

TEST(LeaderElection, MembershipFollowsReplicasJoiningAndDyingAndSlotsMoveWithIt) {
  // What a SHARED_STREAM group's split of the input follows: every join and every death
  // renumbers the slots after it, on each replica at its next refresh.
  LeaderElection a("a", 200, 0, options());
  a.refresh(kSecond);
  EXPECT_EQ(a.members(), std::vector<std::string>{"a"});
  a.heard("b", 300, false, false, kSecond);  // a younger replica joins: it goes last
  a.refresh(kSecond);
  EXPECT_EQ(a.members(), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(a.slot(), 0u);
  a.heard("c", 100, false, false, kSecond + 1);  // an older one (restarted clock aside): first
  a.refresh(kSecond + 1);
  EXPECT_EQ(a.members(), (std::vector<std::string>{"c", "a", "b"}));
  EXPECT_EQ(a.slot(), 1u);
  a.heard("c", 100, false, false, 2 * kSecond);  // c keeps announcing, b falls silent
  a.refresh(2 * kSecond + kSecond / 2);
  EXPECT_EQ(a.members(), (std::vector<std::string>{"c", "a"}));
  EXPECT_EQ(a.slot(), 1u);
  a.heard("c", 100, false, /*leaving=*/true, 2 * kSecond + kSecond / 2);  // c stops cleanly
  a.refresh(2 * kSecond + kSecond / 2);
  EXPECT_EQ(a.members(), std::vector<std::string>{"a"});
  EXPECT_EQ(a.slot(), 0u);
  a.heard("b", 300, false, false, 3 * kSecond);  // b comes back: a new member again
  a.refresh(3 * kSecond);
  EXPECT_EQ(a.members(), (std::vector<std::string>{"a", "b"}));
}

TEST(LeaderElection, TheGroupsFirstActiveHasNoPredecessorAndASuccessorNamesTheReplicaItTookOverFrom) {
  LeaderElection a("a", 100, 0, options());
  LeaderElection b("b", 200, 0, options());
  b.heard("a", 100, false, false, kSecond);  // both standby: nobody to take over from yet
  EXPECT_EQ(b.decide(kSecond), Decision::kStayStandby);
  EXPECT_EQ(b.predecessor(), "");
  EXPECT_EQ(a.decide(2 * kSecond), Decision::kBecomeActive);
  EXPECT_EQ(a.predecessor(), "");  // a fresh job, not a continued one
  b.heard("a", 100, true, false, 2 * kSecond);
  EXPECT_EQ(b.decide(2 * kSecond), Decision::kStayStandby);
  EXPECT_EQ(b.decide(4 * kSecond), Decision::kBecomeActive);  // a's lease ran out
  EXPECT_EQ(b.predecessor(), "a");
  // A replica that started after the active one was gone has nobody to continue.
  LeaderElection c("c", 300, 5 * kSecond, options());
  EXPECT_EQ(c.decide(8 * kSecond), Decision::kBecomeActive);
  EXPECT_EQ(c.predecessor(), "");
}

TEST(ReplicaName, TwoNamesDrawnInOneProcessDiffer) {
  // Containers sharing a network namespace share the host name, and each service is pid 1.
  const std::string a = replica_name(), b = replica_name();
  EXPECT_NE(a, b);
  EXPECT_EQ(a.substr(0, a.rfind('-')), b.substr(0, b.rfind('-')));  // same "<host>/<pid>"
}

// ------------------------------------------------------------------------------ over a bus

struct Replica {
  Replica(FakeBus& bus, const std::string& name, int64_t rank)
      : node(bus, executor, diagnostics), thread([this] { executor.spin(); }) {
    Leadership::Options o;
    o.group = "calibration/default";
    o.replica = name;
    o.rank = rank;
    o.election = options(/*lease_s=*/0.3, /*claim_after_s=*/0.3);
    o.election.announce_period_s = 0.02;
    on_executor([&] {
      leadership = std::make_unique<Leadership>(node, o);
      leadership->on_change([this](bool active) {
        if (active) became_active_ns = steady_now_ns();
        if (!active) stepped_down = true;
      });
    });
  }
  ~Replica() { stop(); }
  void stop() {
    if (!thread.joinable()) return;
    on_executor([&] { leadership.reset(); });  // announces LEAVING
    executor.stop();
    thread.join();
  }
  // Stops without a word, as kill -9 would.
  void kill() {
    if (!thread.joinable()) return;
    executor.stop();
    thread.join();
  }
  template <class F>
  void on_executor(F&& f) {
    std::promise<void> done;
    executor.post([&] {
      f();
      done.set_value();
    });
    done.get_future().wait();
  }
  bool active() const { return leadership && leadership->active(); }

  Executor executor;
  Diagnostics diagnostics;
  FakeNode node;
  std::thread thread;
  std::unique_ptr<Leadership> leadership;
  std::atomic<StampNs> became_active_ns{0};
  std::atomic<bool> stepped_down{false};
};

uint64_t counter(const Diagnostics& diagnostics, const std::string& name) {
  for (const auto& [key, value] : diagnostics.snapshot())
    if (key == name) return value;
  return 0;
}

bool wait_for(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (condition()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return condition();
}

TEST(Leadership, TwoReplicasAgreeOnTheOlderAndTheOtherTakesOverWhenItIsKilled) {
  FakeBus bus;
  auto a = std::make_unique<Replica>(bus, "a", 100);
  Replica b(bus, "b", 200);
  ASSERT_TRUE(wait_for([&] { return a->active(); }, 3s));
  std::this_thread::sleep_for(400ms);  // longer than b's claim delay
  EXPECT_FALSE(b.active());
  const StampNs killed = steady_now_ns();
  a->kill();
  ASSERT_TRUE(wait_for([&] { return b.active(); }, 3s));
  // The lease (0.3 s) and at most an announce period or two, not much more.
  const double handover_s = to_seconds(b.became_active_ns.load() - killed);
  EXPECT_GT(handover_s, 0.25);
  EXPECT_LT(handover_s, 1.5);
  EXPECT_EQ(counter(b.diagnostics, "leadership/became_active"), 1u);
  a.reset();
}

TEST(Leadership, ACleanStopHandsOverWithoutWaitingOutTheLease) {
  FakeBus bus;
  auto a = std::make_unique<Replica>(bus, "a", 100);
  Replica b(bus, "b", 200);
  ASSERT_TRUE(wait_for([&] { return a->active(); }, 3s));
  std::this_thread::sleep_for(400ms);
  const StampNs stopped = steady_now_ns();
  a->stop();
  ASSERT_TRUE(wait_for([&] { return b.active(); }, 3s));
  EXPECT_LT(to_seconds(b.became_active_ns.load() - stopped), 0.25);  // well inside the 0.3 s lease
}

TEST(Leadership, AnActiveReplicaSilentForLongerThanItsLeaseStepsDownWhenItResumes) {
  FakeBus bus;
  Replica a(bus, "a", 100);
  Replica b(bus, "b", 200);
  ASSERT_TRUE(wait_for([&] { return a.active(); }, 3s));
  std::this_thread::sleep_for(400ms);
  // a's executor stalls for 0.6 s (its lease is 0.3 s): b takes over meanwhile.
  a.executor.post([] { std::this_thread::sleep_for(600ms); });
  ASSERT_TRUE(wait_for([&] { return b.active(); }, 3s));
  // a resumes, ranks first, but must not act on over b.
  ASSERT_TRUE(wait_for([&] { return a.stepped_down.load(); }, 3s));
  EXPECT_FALSE(a.active());
  std::this_thread::sleep_for(100ms);
  EXPECT_TRUE(b.active());
  EXPECT_EQ(counter(a.diagnostics, "leadership/stepped_down"), 1u);
}

TEST(Leadership, AMalformedAnnouncementIsCountedAndChangesNothing) {
  FakeBus bus;
  Replica a(bus, "a", 100);
  ASSERT_TRUE(wait_for([&] { return a.active(); }, 3s));
  Executor executor;
  Diagnostics diagnostics;
  FakeNode intruder(bus, executor, diagnostics);
  auto pub = intruder.advertise<proxfusion_msgs::msg::LeadershipAnnouncement>(topics::kLeadership, qos::kSensor);
  proxfusion_msgs::msg::LeadershipAnnouncement bad;
  bad.group("calibration/default");
  bad.replica("");  // names no replica
  bad.rank(1);
  bad.role(proxfusion_msgs::msg::LeadershipAnnouncement_Constants::ACTIVE);
  bad.lease(1.0);
  pub.publish(bad);
  bad.replica("z");
  bad.lease(std::nan(""));
  pub.publish(bad);
  bad.lease(1.0);
  bad.rank(0);  // not a start time: it would win every election
  pub.publish(bad);
  bad.rank(1);
  bad.role(proxfusion_msgs::msg::LeadershipAnnouncement_Constants::MEMBER);  // of the other mode
  pub.publish(bad);
  ASSERT_TRUE(
      wait_for([&] { return counter(a.diagnostics, std::string("malformed/") + topics::kLeadership) == 4; }, 2s));
  std::this_thread::sleep_for(100ms);
  EXPECT_TRUE(a.active());
  EXPECT_FALSE(a.stepped_down);
}

}  // namespace
}  // namespace proxfusion
