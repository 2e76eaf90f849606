#pragma once
// Conversions between the Protobuf geometry of configs, scenes, reports and persisted state
// (idl/proto/common.proto: Vec3, Quaternion, Pose; and every message with a `translation` Vec3 and
// a `rotation` Quaternion, such as PoseQuat or TagPoseReport) and Eigen. The one place that does
// it: services do not write their own.
//
// The functions live in the Protobuf types' namespace (proxfusion::pb), so argument-dependent
// lookup finds them from any namespace, also where a service has its own to_eigen() or
// to_proto() overloads (e.g. proxfusion::msgs for the DDS types). Only forward declarations of
// the Protobuf classes are needed here; callers include the generated headers they use.
#include "proxfusion/common/geometry.h"

namespace proxfusion::pb {

class Vec3;
class Quaternion;
class Pose;

Vector3 to_eigen(const Vec3& v);
/// As stored, not normalised (make_pose() normalises).
proxfusion::Quaternion to_eigen(const Quaternion& q);
/// The quaternion when one is set, else translation and roll-pitch-yaw (make_pose_rpy: R =
/// Rz(yaw) Ry(pitch) Rx(roll)); an unset Pose is the identity.
Isometry3 to_eigen(const Pose& pose);

void to_proto(const Vector3& v, Vec3* out);
void to_proto(const proxfusion::Quaternion& q, Quaternion* out);
/// Translation and quaternion (rpy is cleared), so that to_eigen() gives the pose back.
void to_proto(const Isometry3& pose, Pose* out);

/// The pose in a message with `translation` (Vec3) and `rotation` (Quaternion) fields, e.g.
/// PoseQuat (the rotation is normalised).
template <class Message>
Isometry3 pose_from_proto(const Message& message) {
  return make_pose(to_eigen(message.translation()), to_eigen(message.rotation()));
}
/// Sets such a message's `translation` and `rotation` from a pose.
template <class Message>
void pose_to_proto(const Isometry3& pose, Message* out) {
  to_proto(Vector3(pose.translation()), out->mutable_translation());
  to_proto(proxfusion::Quaternion(pose.linear()), out->mutable_rotation());
}

}  // namespace proxfusion::pb
