#include "proxfusion/transport/fake_node.h"

#include <gtest/gtest.h>

#include "proxfusion/transport/qos.h"

namespace proxfusion {
namespace {

using namespace std::chrono_literals;

struct TwoNodes {
  FakeBus bus;
  Executor executor;
  Diagnostics diagnostics_a, diagnostics_b;
  FakeNode a{bus, executor, diagnostics_a};
  FakeNode b{bus, executor, diagnostics_b};
};

TEST(FakeNode, DeliversSamplesOnTheExecutorThread) {
  TwoNodes t;
  std::vector<int32_t> received;
  auto sub = t.b.subscribe<builtin_interfaces::msg::Time>(
      "rt/t", qos::kState, [&](const builtin_interfaces::msg::Time& time) { received.push_back(time.sec()); });
  auto pub = t.a.advertise<builtin_interfaces::msg::Time>("rt/t", qos::kState);
  EXPECT_EQ(pub.matched_subscribers(), 1u);
  builtin_interfaces::msg::Time time;
  for (int i = 1; i <= 3; ++i) {
    time.sec(i);
    pub.publish(time);
  }
  EXPECT_TRUE(received.empty());  // nothing runs until the executor spins
  EXPECT_TRUE(t.executor.spin_until([&] { return received.size() == 3; }, 1s));
  EXPECT_EQ(received, (std::vector<int32_t>{1, 2, 3}));
}

TEST(FakeNode, FullMailboxDropsTheOldestAndCountsIt) {
  TwoNodes t;
  std::vector<int32_t> received;
  SubscribeOptions options;
  options.queue_depth = 2;
  auto sub = t.b.subscribe<builtin_interfaces::msg::Time>(
      "rt/t", qos::kSensor, [&](const builtin_interfaces::msg::Time& time) { received.push_back(time.sec()); },
      options);
  auto pub = t.a.advertise<builtin_interfaces::msg::Time>("rt/t", qos::kSensor);
  builtin_interfaces::msg::Time time;
  for (int i = 1; i <= 5; ++i) {
    time.sec(i);
    pub.publish(time);
  }
  t.executor.spin_until([&] { return received.size() == 2; }, 1s);
  EXPECT_EQ(received, (std::vector<int32_t>{4, 5}));
  EXPECT_EQ(t.diagnostics_b.value("dropped/rt/t"), 3u);
}

TEST(FakeNode, LatchedTopicReachesALateSubscriber) {
  TwoNodes t;
  auto pub = t.a.advertise<builtin_interfaces::msg::Time>("rt/latched", qos::kLatched);
  builtin_interfaces::msg::Time time;
  time.sec(42);
  pub.publish(time);
  int32_t got = 0;
  auto sub = t.b.subscribe<builtin_interfaces::msg::Time>(
      "rt/latched", qos::kLatched, [&](const builtin_interfaces::msg::Time& sample) { got = sample.sec(); });
  EXPECT_TRUE(t.executor.spin_until([&] { return got == 42; }, 1s));
}

TEST(FakeNode, ATopicCarriesOneType) {
  TwoNodes t;
  auto pub = t.a.advertise<builtin_interfaces::msg::Time>("rt/x", qos::kState);
  EXPECT_THROW(t.b.advertise<builtin_interfaces::msg::Duration>("rt/x", qos::kState), std::logic_error);
}

TEST(FakeNode, DestroyedSubscriptionReceivesNothing) {
  TwoNodes t;
  int calls = 0;
  auto sub = t.b.subscribe<builtin_interfaces::msg::Time>("rt/t", qos::kState,
                                                          [&](const builtin_interfaces::msg::Time&) { ++calls; });
  auto pub = t.a.advertise<builtin_interfaces::msg::Time>("rt/t", qos::kState);
  pub.publish(builtin_interfaces::msg::Time());
  sub.reset();  // a drain task is queued but the mailbox is gone
  pub.publish(builtin_interfaces::msg::Time());
  t.executor.spin_until([] { return false; }, 10ms);
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(pub.matched_subscribers(), 0u);
}

TEST(FakeNode, ThrowingCallbackIsCountedAndTheNextSampleStillArrives) {
  TwoNodes t;
  int calls = 0;
  auto sub =
      t.b.subscribe<builtin_interfaces::msg::Time>("rt/t", qos::kState, [&](const builtin_interfaces::msg::Time& time) {
        ++calls;
        if (time.sec() == 1) throw std::runtime_error("bad");
      });
  auto pub = t.a.advertise<builtin_interfaces::msg::Time>("rt/t", qos::kState);
  builtin_interfaces::msg::Time time;
  time.sec(1);
  pub.publish(time);
  time.sec(2);
  pub.publish(time);
  EXPECT_TRUE(t.executor.spin_until([&] { return calls == 2; }, 1s));
  EXPECT_EQ(t.diagnostics_b.value("callback_exceptions/rt/t"), 1u);
}

TEST(FakeNode, ALoanedSampleIsAHeapSampleThatPublishesOnceOrNotAtAll) {
  TwoNodes t;
  std::vector<int32_t> received;
  auto sub = t.b.subscribe<builtin_interfaces::msg::Time>(
      "rt/t", qos::kState, [&](const builtin_interfaces::msg::Time& time) { received.push_back(time.sec()); });
  auto pub = t.a.advertise<builtin_interfaces::msg::Time>("rt/t", qos::kState);
  {
    auto sample = pub.loan();
    ASSERT_TRUE(sample);
    EXPECT_FALSE(sample.lent());  // the fake transport has no memory of its own to lend
    sample->sec(7);
    EXPECT_TRUE(pub.publish(std::move(sample)));
    EXPECT_FALSE(sample);  // published: empty now, and publishing it again does nothing
    EXPECT_FALSE(pub.publish(std::move(sample)));
  }
  {
    auto dropped = pub.loan();
    dropped->sec(8);  // dropped unpublished: goes back, nothing is sent
  }
  auto moved = pub.loan();
  moved->sec(9);
  auto other = std::move(moved);
  EXPECT_TRUE(pub.publish(std::move(other)));
  EXPECT_TRUE(t.executor.spin_until([&] { return received.size() == 2; }, 1s));
  t.executor.spin_until([] { return false; }, 20ms);
  EXPECT_EQ(received, (std::vector<int32_t>{7, 9}));
  EXPECT_FALSE(Publisher<builtin_interfaces::msg::Time>().loan());  // an empty publisher lends nothing
}

TEST(FakeNode, InPlaceSamplesComeWithACheckThatATestCanTurn) {
  TwoNodes t;
  std::vector<std::pair<int32_t, bool>> received;
  auto sub = t.b.subscribe_in_place<builtin_interfaces::msg::Time>(
      "rt/t", qos::kSensor, [&](const builtin_interfaces::msg::Time& time, const SampleCheck& check) {
        received.emplace_back(time.sec(), check.intact());
      });
  auto pub = t.a.advertise<builtin_interfaces::msg::Time>("rt/t", qos::kSensor);
  builtin_interfaces::msg::Time time;
  time.sec(1);
  pub.publish(time);
  ASSERT_TRUE(t.executor.spin_until([&] { return received.size() == 1; }, 1s));
  t.bus.set_in_place_samples_intact(false);
  time.sec(2);
  pub.publish(time);
  ASSERT_TRUE(t.executor.spin_until([&] { return received.size() == 2; }, 1s));
  EXPECT_EQ(received, (std::vector<std::pair<int32_t, bool>>{{1, true}, {2, false}}));
}

TEST(FakeNode, OnTheMiddlewareThreadTheCallbackRunsAtPublishWithoutTheExecutor) {
  TwoNodes t;
  std::vector<int32_t> received;
  SubscribeOptions options;
  options.on_middleware_thread = true;
  options.queue_depth = 1;  // no mailbox: nothing is dropped however many come
  auto sub = t.b.subscribe<builtin_interfaces::msg::Time>(
      "rt/t", qos::kSensor, [&](const builtin_interfaces::msg::Time& time) { received.push_back(time.sec()); },
      options);
  auto pub = t.a.advertise<builtin_interfaces::msg::Time>("rt/t", qos::kSensor);
  builtin_interfaces::msg::Time time;
  for (int i = 1; i <= 3; ++i) {
    time.sec(i);
    pub.publish(time);
  }
  EXPECT_EQ(received, (std::vector<int32_t>{1, 2, 3}));  // the executor never spun
  EXPECT_EQ(t.diagnostics_b.value("dropped/rt/t"), 0u);
}

}  // namespace
}  // namespace proxfusion
