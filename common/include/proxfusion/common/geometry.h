#pragma once
// Geometry helpers on Eigen. Poses are named by monogram: X_AB is the pose of frame B in frame A
// (it maps points expressed in B to A: p_AQ = X_AB * p_BQ). Metres and radians throughout.
#include <Eigen/Geometry>
#include <vector>

namespace proxfusion {

using Isometry3 = Eigen::Isometry3d;
using Vector3 = Eigen::Vector3d;
using Quaternion = Eigen::Quaterniond;

/// Pose from a translation and a (not necessarily normalised) quaternion.
Isometry3 make_pose(const Vector3& translation, const Quaternion& rotation);
/// Pose from a translation and roll-pitch-yaw, R = Rz(yaw) * Ry(pitch) * Rx(roll).
Isometry3 make_pose_rpy(const Vector3& translation, double roll, double pitch, double yaw);
/// Rotation of `angle` rad about base +z.
Eigen::Matrix3d rotation_z(double angle);
/// Yaw (rotation about +z) of a rotation, in (-pi, pi].
double yaw_of(const Eigen::Matrix3d& rotation);

/// Angle of the relative rotation between a and b, in [0, pi].
double rotation_angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);
/// Distance between the origins plus the angle between the rotations.
struct PoseDifference {
  double translation = 0.0;  ///< m
  double rotation = 0.0;     ///< rad
};
PoseDifference pose_difference(const Isometry3& a, const Isometry3& b);

/// A camera's optical frame (z forward, x right, y down) at `eye` looking at `target`, with image
/// "up" towards `up`: X_WorldCamera. Looking along `up`, x is z.unitOrthogonal() (for a camera
/// looking straight down with up = +z: world +y).
Isometry3 look_at(const Vector3& eye, const Vector3& target, const Vector3& up = Vector3::UnitZ());

/// Interpolates between two poses: linear in translation, slerp in rotation; t in [0, 1].
Isometry3 interpolate(const Isometry3& a, const Isometry3& b, double t);

/// Mean of rotations as the principal eigenvector of the sum of quaternion outer products
/// (Markley et al. 2007); robust to the q/-q ambiguity. Weights default to 1.
Quaternion average_rotation(const std::vector<Quaternion>& rotations, const std::vector<double>& weights = {});
/// Mean translation and average_rotation of the poses.
Isometry3 average_pose(const std::vector<Isometry3>& poses);

/// Wraps an angle to (-pi, pi].
double wrap_angle(double angle);

}  // namespace proxfusion
