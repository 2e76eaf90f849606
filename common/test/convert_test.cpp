#include "proxfusion/msgs/convert.h"

#include <gtest/gtest.h>

namespace proxfusion::msgs {
namespace {

TEST(Convert, StampRoundTripsThroughRosTime) {
  for (StampNs stamp : {StampNs(0), StampNs(1'700'000'000'123'456'789), StampNs(-1)}) {
    EXPECT_EQ(to_stamp(to_time(stamp)), stamp);
  }
  const auto time = to_time(1'500'000'000);
  EXPECT_EQ(time.sec(), 1);
  EXPECT_EQ(time.nanosec(), 500'000'000u);
}

TEST(Convert, PoseRoundTrips) {
  const Isometry3 X_AB = make_pose_rpy(Vector3(0.1, -0.2, 0.3), 0.4, -0.5, 0.6);
  const Isometry3 back = to_eigen(to_pose(X_AB));
  EXPECT_TRUE(back.isApprox(X_AB, 1e-12));
  EXPECT_TRUE(to_eigen(to_transform(X_AB)).isApprox(X_AB, 1e-12));
}

TEST(Convert, InvalidPosesAreRecognised) {
  geometry_msgs::msg::Pose pose;
  EXPECT_TRUE(is_valid(pose));  // identity quaternion by IDL default
  pose.orientation().w(0.0);
  EXPECT_FALSE(is_valid(pose));
  pose.orientation().w(1.0);
  pose.position().x(std::nan(""));
  EXPECT_FALSE(is_valid(pose));
}

}  // namespace
}  // namespace proxfusion::msgs
