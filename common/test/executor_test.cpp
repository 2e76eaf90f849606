#include "proxfusion/common/executor.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

namespace proxfusion {
namespace {

using namespace std::chrono_literals;

TEST(Executor, RunsPostedTasksInOrderOnTheSpinningThread) {
  Executor executor;
  std::vector<int> order;
  const auto spinning_thread = std::this_thread::get_id();
  std::thread producer([&] {
    for (int i = 0; i < 100; ++i) executor.post([&order, i] { order.push_back(i); });
  });
  producer.join();
  bool same_thread = true;
  executor.post([&] { same_thread = std::this_thread::get_id() == spinning_thread; });
  EXPECT_TRUE(executor.spin_until([&] { return order.size() == 100; }, 5s));
  executor.spin_once(0ms);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(order[i], i);
  EXPECT_TRUE(same_thread);
}

TEST(Executor, StopFromAnotherThreadEndsSpin) {
  Executor executor;
  std::thread stopper([&] {
    std::this_thread::sleep_for(20ms);
    executor.stop();
  });
  executor.spin();  // must return
  stopper.join();
  EXPECT_TRUE(executor.stopped());
}

TEST(Executor, PeriodicTimerFiresRepeatedlyAndCanBeCancelled) {
  Executor executor;
  int fired = 0;
  Executor::TimerId id = 0;
  id = executor.every(1ms, [&] {
    if (++fired == 3) executor.cancel(id);
  });
  EXPECT_TRUE(executor.spin_until([&] { return fired == 3; }, 5s));
  executor.spin_until([] { return false; }, 20ms);
  EXPECT_EQ(fired, 3);
}

TEST(Executor, OneShotTimerFiresOnce) {
  Executor executor;
  int fired = 0;
  executor.after(1ms, [&] { ++fired; });
  executor.spin_until([] { return false; }, 30ms);
  EXPECT_EQ(fired, 1);
}

TEST(Executor, SpinUntilTimesOut) {
  Executor executor;
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(executor.spin_until([] { return false; }, 20ms));
  EXPECT_GE(std::chrono::steady_clock::now() - start, 20ms);
}

TEST(Executor, TasksPostedAfterStopAreDiscarded) {
  Executor executor;
  executor.stop();
  bool ran = false;
  executor.post([&] { ran = true; });
  EXPECT_FALSE(executor.spin_once(0ms));
  EXPECT_FALSE(ran);
}

}  // namespace
}  // namespace proxfusion
