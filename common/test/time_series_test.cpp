#include "proxfusion/common/time_series.h"

#include <gtest/gtest.h>

namespace proxfusion {
namespace {

TEST(TimeSeries, InterpolatesAPoseBetweenBracketingStates) {
  TimeSeries<Isometry3> history;
  history.insert(1000, make_pose_rpy(Vector3(0, 0, 0), 0, 0, 0));
  history.insert(2000, make_pose_rpy(Vector3(1, 0, 0), 0, 0, 0));
  const auto pose = pose_at(history, 1250, 5000);
  ASSERT_TRUE(pose.has_value());
  EXPECT_NEAR(pose->translation().x(), 0.25, 1e-12);
}

TEST(TimeSeries, ExactStampNeedsNoNeighbour) {
  TimeSeries<double> history;
  history.insert(1000, 1.0);
  history.insert(2000, 2.0);
  EXPECT_DOUBLE_EQ(*value_at(history, 2000, 1), 2.0);
  EXPECT_DOUBLE_EQ(*value_at(history, 1000, 1), 1.0);
}

TEST(TimeSeries, OutsideTheHistoryOrAcrossAGapGivesNothing) {
  TimeSeries<double> history;
  history.insert(1000, 1.0);
  history.insert(9000, 2.0);
  EXPECT_FALSE(value_at(history, 500, 100000).has_value());   // before
  EXPECT_FALSE(value_at(history, 9500, 100000).has_value());  // after: the state is not known yet
  EXPECT_FALSE(value_at(history, 5000, 1000).has_value());    // bracket wider than the gap allowed
}

TEST(TimeSeries, RejectsOutOfOrderAndForgetsOldEntries) {
  TimeSeries<double> history(1000);
  EXPECT_TRUE(history.insert(1000, 1.0));
  EXPECT_FALSE(history.insert(900, 0.0));
  for (StampNs t = 1100; t <= 5000; t += 100) history.insert(t, 1.0);
  EXPECT_GE(history.oldest().stamp, 4000);
}

}  // namespace
}  // namespace proxfusion
