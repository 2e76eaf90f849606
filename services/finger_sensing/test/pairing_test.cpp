// Pairing each sample with the arm pose and gripper width at the sample's own stamp.
#include <gtest/gtest.h>

#include "proxfusion/finger_sensing/pairing.h"

namespace proxfusion::finger_sensing {
namespace {

constexpr StampNs kMs = 1'000'000;

RawSample sample_at(StampNs stamp, uint32_t sequence = 0) {
  RawSample s;
  s.stamp = stamp;
  s.sequence = sequence;
  return s;
}

Isometry3 tool_at(double x) { return make_pose(Vector3(x, 0.0, 0.5), Quaternion::Identity()); }

struct Collector {
  std::vector<PairedSample> paired;
  StatePairer::Output output() {
    return [this](const PairedSample& s) { paired.push_back(s); };
  }
};

TEST(StatePairer, InterpolatesTheStateAtTheSamplesStampNotTheLatest) {
  Collector out;
  StatePairer pairer({}, out.output());
  pairer.add_arm(1000 * kMs, tool_at(0.0), 0);
  pairer.add_gripper(1000 * kMs, 0.02, 0);
  pairer.add_sample(sample_at(1003 * kMs, 7), 0);
  EXPECT_TRUE(out.paired.empty()) << "must wait for a state after the sample";
  pairer.add_arm(1010 * kMs, tool_at(0.1), 0);
  EXPECT_TRUE(out.paired.empty()) << "the gripper has not reached the stamp yet";
  pairer.add_gripper(1010 * kMs, 0.04, 0);
  ASSERT_EQ(out.paired.size(), 1u);
  const PairedSample& p = out.paired[0];
  EXPECT_EQ(p.raw.sequence, 7u);
  EXPECT_NEAR(p.X_BaseTool.translation().x(), 0.03, 1e-12);
  EXPECT_NEAR(p.width, 0.026, 1e-12);
  EXPECT_EQ(p.arm_stamp, 1000 * kMs);  // the nearer of the two
  // Later states move on, but the sample kept the pose of its own time.
  pairer.add_arm(1020 * kMs, tool_at(5.0), 0);
  EXPECT_NEAR(out.paired[0].X_BaseTool.translation().x(), 0.03, 1e-12);
}

TEST(StatePairer, PairsAStateWithTheSameStampExactly) {
  Collector out;
  StatePairer pairer({}, out.output());
  pairer.add_arm(10 * kMs, tool_at(0.2), 0);
  pairer.add_gripper(10 * kMs, 0.05, 0);
  pairer.add_sample(sample_at(10 * kMs), 0);
  ASSERT_EQ(out.paired.size(), 1u);
  EXPECT_NEAR(out.paired[0].X_BaseTool.translation().x(), 0.2, 1e-12);
  EXPECT_EQ(out.paired[0].arm_stamp, 10 * kMs);
}

TEST(StatePairer, HoldsSamplesInOrderUntilTheStatesArrive) {
  Collector out;
  StatePairer pairer({}, out.output());
  pairer.add_arm(0 * kMs + 1, tool_at(0.0), 0);
  pairer.add_gripper(1, 0.0, 0);
  for (int k = 1; k <= 5; ++k) pairer.add_sample(sample_at(k * 10 * kMs, k), 0);
  EXPECT_EQ(pairer.pending(), 5u);
  pairer.add_gripper(100 * kMs, 0.1, 0);
  pairer.add_arm(30 * kMs, tool_at(0.3), 0);
  ASSERT_EQ(out.paired.size(), 3u);
  pairer.add_arm(100 * kMs, tool_at(1.0), 0);
  ASSERT_EQ(out.paired.size(), 5u);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(out.paired[k].raw.sequence, static_cast<uint32_t>(k + 1));
  EXPECT_EQ(pairer.stats().paired, 5u);
  EXPECT_EQ(pairer.stats().unpaired(), 0u);
}

TEST(StatePairer, CountsSamplesOlderThanTheStateHistory) {
  Collector out;
  StatePairer pairer({}, out.output());
  pairer.add_arm(100 * kMs, tool_at(0.0), 0);
  pairer.add_gripper(100 * kMs, 0.0, 0);
  pairer.add_sample(sample_at(50 * kMs), 0);
  EXPECT_TRUE(out.paired.empty());
  EXPECT_EQ(pairer.stats().before_history, 1u);
  EXPECT_EQ(pairer.pending(), 0u);
  EXPECT_EQ(pairer.last_unpaired_reason(), "before_history");
}

TEST(StatePairer, CountsSamplesBetweenStatesTooFarApart) {
  Collector out;
  PairingSettings settings;
  settings.max_state_gap_ns = 100 * kMs;
  StatePairer pairer(settings, out.output());
  pairer.add_arm(0 * kMs + 1, tool_at(0.0), 0);
  pairer.add_gripper(1, 0.0, 0);
  pairer.add_sample(sample_at(250 * kMs), 0);
  pairer.add_arm(500 * kMs, tool_at(1.0), 0);  // 0.5 s between arm states: where was the hand?
  pairer.add_gripper(500 * kMs, 0.0, 0);
  EXPECT_TRUE(out.paired.empty());
  EXPECT_EQ(pairer.stats().gap, 1u);
}

TEST(StatePairer, GivesUpOnASampleWhenTheStatesStop) {
  Collector out;
  PairingSettings settings;
  settings.max_wait_ns = 200 * kMs;
  StatePairer pairer(settings, out.output());
  pairer.add_arm(1, tool_at(0.0), 0);
  pairer.add_gripper(1, 0.0, 0);
  // A sample every 10 ms of host time, no state after the first: those that waited more than
  // 200 ms of host time are given up.
  for (int k = 1; k <= 30; ++k) pairer.add_sample(sample_at(k * 10 * kMs), k * 10 * kMs);
  EXPECT_EQ(pairer.stats().timeout, 9u);
  EXPECT_EQ(pairer.pending(), 21u);
  EXPECT_TRUE(out.paired.empty());
}

TEST(StatePairer, WaitsForABurstOfStatesFarBehindInSampleTime) {
  // Fast mode: a second of samples arrives before the states of that second, within a few ms.
  Collector out;
  PairingSettings settings;
  settings.max_wait_ns = 200 * kMs;
  settings.max_pending = 1000;
  StatePairer pairer(settings, out.output());
  pairer.add_arm(1, tool_at(0.0), 0);
  pairer.add_gripper(1, 0.0, 0);
  for (int k = 1; k <= 100; ++k) pairer.add_sample(sample_at(k * 10 * kMs), 1 * kMs);
  for (int k = 1; k <= 100; ++k) {
    pairer.add_arm(k * 10 * kMs, tool_at(0.001 * k), 3 * kMs);
    pairer.add_gripper(k * 10 * kMs, 0.0, 3 * kMs);
  }
  EXPECT_EQ(out.paired.size(), 100u);
  EXPECT_EQ(pairer.stats().unpaired(), 0u);
}

TEST(StatePairer, DropsTheOldestWhenTooManyWait) {
  Collector out;
  PairingSettings settings;
  settings.max_pending = 4;
  settings.max_wait_ns = 10 * kNsPerSecond;
  StatePairer pairer(settings, out.output());
  for (int k = 1; k <= 10; ++k) pairer.add_sample(sample_at(k * kMs), 0);
  EXPECT_EQ(pairer.stats().overflow, 6u);
  EXPECT_EQ(pairer.pending(), 4u);
}

TEST(StatePairer, DropsOutOfOrderSamplesAndStates) {
  Collector out;
  StatePairer pairer({}, out.output());
  pairer.add_sample(sample_at(20 * kMs), 0);
  pairer.add_sample(sample_at(20 * kMs), 0);  // the same stamp again
  pairer.add_sample(sample_at(10 * kMs), 0);
  EXPECT_EQ(pairer.stats().out_of_order_samples, 2u);
  pairer.add_arm(30 * kMs, tool_at(0.0), 0);
  pairer.add_arm(25 * kMs, tool_at(0.0), 0);
  EXPECT_EQ(pairer.stats().out_of_order_states, 1u);
}

}  // namespace
}  // namespace proxfusion::finger_sensing
