#include "proxfusion/common/diagnostics.h"

#include <gtest/gtest.h>

#include <thread>

namespace proxfusion {
namespace {

TEST(Diagnostics, CountersAreSharedByNameAndSafeAcrossThreads) {
  Diagnostics diagnostics;
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < 1000; ++i) diagnostics.count("malformed/rt/x");
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(diagnostics.value("malformed/rt/x"), 4000u);
  EXPECT_EQ(diagnostics.value("never"), 0u);
}

TEST(Diagnostics, SnapshotIsSortedByName) {
  Diagnostics diagnostics;
  diagnostics.count("b");
  diagnostics.count("a", 3);
  const auto snapshot = diagnostics.snapshot();
  ASSERT_EQ(snapshot.size(), 2u);
  EXPECT_EQ(snapshot[0].first, "a");
  EXPECT_EQ(snapshot[0].second, 3u);
}

TEST(Diagnostics, HealthStartsAsStarting) {
  Diagnostics diagnostics;
  EXPECT_EQ(diagnostics.health(), Health::kStarting);
  diagnostics.set_health(Health::kWarn, "no tag in view");
  EXPECT_EQ(diagnostics.health(), Health::kWarn);
  EXPECT_EQ(diagnostics.message(), "no tag in view");
}

}  // namespace
}  // namespace proxfusion
