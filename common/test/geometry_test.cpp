#include "proxfusion/common/geometry.h"

#include <gtest/gtest.h>

#include <random>

namespace proxfusion {
namespace {

TEST(Geometry, MonogramCompositionMapsPointsBetweenFrames) {
  // X_AB: B is 1 m along A's x and turned 90 degrees about z.
  const Isometry3 X_AB = make_pose_rpy(Vector3(1, 0, 0), 0, 0, M_PI / 2);
  const Vector3 p_BQ(1, 0, 0);
  const Vector3 p_AQ = X_AB * p_BQ;
  EXPECT_NEAR(p_AQ.x(), 1.0, 1e-12);
  EXPECT_NEAR(p_AQ.y(), 1.0, 1e-12);
  EXPECT_TRUE((X_AB.inverse() * p_AQ).isApprox(p_BQ, 1e-12));
}

TEST(Geometry, YawOfRotationZRoundTrips) {
  for (double yaw : {-3.0, -1.0, 0.0, 0.5, 3.1}) EXPECT_NEAR(yaw_of(rotation_z(yaw)), yaw, 1e-12);
}

TEST(Geometry, AverageRotationHandlesTheQuaternionSignAmbiguity) {
  const Quaternion q(Eigen::AngleAxisd(0.3, Vector3::UnitZ()));
  const Quaternion minus_q(-q.w(), -q.x(), -q.y(), -q.z());
  const Quaternion mean = average_rotation({q, minus_q, q});
  EXPECT_NEAR(q.angularDistance(mean), 0.0, 1e-9);
}

TEST(Geometry, AveragePoseOfNoisyPosesIsNearTheTruth) {
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 0.01);
  const Isometry3 truth = make_pose_rpy(Vector3(0.5, -0.2, 1.0), 0.1, -0.2, 0.3);
  std::vector<Isometry3> poses;
  for (int i = 0; i < 200; ++i) {
    poses.push_back(make_pose_rpy(truth.translation() + Vector3(noise(rng), noise(rng), noise(rng)), 0.1 + noise(rng),
                                  -0.2 + noise(rng), 0.3 + noise(rng)));
  }
  const PoseDifference diff = pose_difference(average_pose(poses), truth);
  EXPECT_LT(diff.translation, 0.003);
  EXPECT_LT(diff.rotation, 0.003);
}

TEST(Geometry, InterpolateHalfwayBetweenPoses) {
  const Isometry3 a = make_pose_rpy(Vector3(0, 0, 0), 0, 0, 0);
  const Isometry3 b = make_pose_rpy(Vector3(2, 0, 0), 0, 0, 1.0);
  const Isometry3 mid = interpolate(a, b, 0.5);
  EXPECT_NEAR(mid.translation().x(), 1.0, 1e-12);
  EXPECT_NEAR(yaw_of(mid.linear()), 0.5, 1e-12);
}

TEST(Geometry, WrapAngle) {
  EXPECT_NEAR(wrap_angle(3 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrap_angle(-M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrap_angle(0.25), 0.25, 1e-12);
}

}  // namespace
}  // namespace proxfusion

namespace proxfusion {
namespace {

TEST(Geometry, LookAtPointsTheOpticalAxisAtTheTargetWithImageDownAgainstUp) {
  const Isometry3 X_WorldCamera = look_at(Vector3(1, 0, 1), Vector3(0, 0, 0));
  const Vector3 p_Camera = X_WorldCamera.inverse() * Vector3(0, 0, 0);
  EXPECT_NEAR(p_Camera.x(), 0.0, 1e-12);
  EXPECT_NEAR(p_Camera.y(), 0.0, 1e-12);
  EXPECT_NEAR(p_Camera.z(), std::sqrt(2.0), 1e-12);
  EXPECT_LT(X_WorldCamera.linear().col(1).z(), 0.0);  // image y (down) points against world up
  EXPECT_TRUE(X_WorldCamera.linear().isUnitary(1e-12));
  EXPECT_NEAR(X_WorldCamera.linear().determinant(), 1.0, 1e-12);
}

TEST(Geometry, LookAtAlongUpStillGivesARotation) {
  const Isometry3 down = look_at(Vector3(0, 0, 1), Vector3(0, 0, 0));
  EXPECT_TRUE(down.linear().isUnitary(1e-12));
  EXPECT_NEAR(down.linear().col(2).z(), -1.0, 1e-12);
  EXPECT_NEAR(down.linear().col(0).y(), 1.0, 1e-12);  // x falls back to world +y
  EXPECT_NEAR(down.linear().determinant(), 1.0, 1e-12);
}

}  // namespace
}  // namespace proxfusion
