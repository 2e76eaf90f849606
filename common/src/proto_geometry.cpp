#include "proxfusion/common/proto_geometry.h"

#include "common.pb.h"

namespace proxfusion::pb {

Vector3 to_eigen(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

proxfusion::Quaternion to_eigen(const Quaternion& q) { return {q.w(), q.x(), q.y(), q.z()}; }

Isometry3 to_eigen(const Pose& pose) {
  const Vector3 t = to_eigen(pose.translation());
  if (pose.has_quaternion()) return make_pose(t, to_eigen(pose.quaternion()));
  return make_pose_rpy(t, pose.rpy().x(), pose.rpy().y(), pose.rpy().z());
}

void to_proto(const Vector3& v, Vec3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

void to_proto(const proxfusion::Quaternion& q, Quaternion* out) {
  out->set_w(q.w());
  out->set_x(q.x());
  out->set_y(q.y());
  out->set_z(q.z());
}

void to_proto(const Isometry3& pose, Pose* out) {
  to_proto(Vector3(pose.translation()), out->mutable_translation());
  out->clear_rpy();
  to_proto(proxfusion::Quaternion(pose.linear()), out->mutable_quaternion());
}

}  // namespace proxfusion::pb
