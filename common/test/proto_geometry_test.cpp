#include "proxfusion/common/proto_geometry.h"

#include <gtest/gtest.h>

#include "common.pb.h"
#include "robot_sim.pb.h"

namespace proxfusion {
namespace {

TEST(ProtoGeometry, Vec3AndQuaternionRoundTrip) {
  pb::Vec3 v;
  to_proto(Vector3(1.5, -2, 3.25), &v);
  EXPECT_EQ(v.x(), 1.5);
  EXPECT_EQ(v.z(), 3.25);
  EXPECT_EQ(to_eigen(v), Vector3(1.5, -2, 3.25));
  pb::Quaternion q;
  to_proto(Quaternion(0.5, 0.5, -0.5, 0.5), &q);
  EXPECT_EQ(q.w(), 0.5);
  EXPECT_EQ(q.y(), -0.5);
  EXPECT_TRUE(to_eigen(q).coeffs().isApprox(Quaternion(0.5, 0.5, -0.5, 0.5).coeffs()));
}

TEST(ProtoGeometry, APoseIsItsQuaternionWhenSetElseItsRollPitchYaw) {
  pb::Pose pose;
  pose.mutable_translation()->set_x(0.1);
  pose.mutable_rpy()->set_z(M_PI / 2);
  const Isometry3 from_rpy = to_eigen(pose);
  EXPECT_TRUE(from_rpy.isApprox(make_pose_rpy(Vector3(0.1, 0, 0), 0, 0, M_PI / 2), 1e-12));
  // A quaternion (not normalised here) wins over rpy.
  pose.mutable_quaternion()->set_w(2.0);
  EXPECT_TRUE(to_eigen(pose).linear().isIdentity(1e-12));
  EXPECT_TRUE(to_eigen(pb::Pose()).isApprox(Isometry3::Identity()));  // unset: identity
}

TEST(ProtoGeometry, PosesRoundTripThroughPoseAndTranslationRotationMessages) {
  const Isometry3 X = make_pose_rpy(Vector3(0.3, -0.2, 0.9), 0.4, -0.3, 2.5);
  pb::Pose pose;
  pose.mutable_rpy()->set_x(1.0);  // cleared: the quaternion alone says the rotation
  to_proto(X, &pose);
  EXPECT_FALSE(pose.has_rpy());
  EXPECT_TRUE(to_eigen(pose).isApprox(X, 1e-12));
  pb::PoseQuat pose_quat;
  pose_to_proto(X, &pose_quat);
  EXPECT_TRUE(pose_from_proto(pose_quat).isApprox(X, 1e-12));
}

}  // namespace
}  // namespace proxfusion
