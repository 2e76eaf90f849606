#include "proxfusion/common/geometry.h"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace proxfusion {

Isometry3 make_pose(const Vector3& translation, const Quaternion& rotation) {
  Isometry3 pose = Isometry3::Identity();
  pose.linear() = rotation.normalized().toRotationMatrix();
  pose.translation() = translation;
  return pose;
}

Isometry3 make_pose_rpy(const Vector3& translation, double roll, double pitch, double yaw) {
  Isometry3 pose = Isometry3::Identity();
  pose.linear() = (Eigen::AngleAxisd(yaw, Vector3::UnitZ()) * Eigen::AngleAxisd(pitch, Vector3::UnitY()) *
                   Eigen::AngleAxisd(roll, Vector3::UnitX()))
                      .toRotationMatrix();
  pose.translation() = translation;
  return pose;
}

Eigen::Matrix3d rotation_z(double angle) { return Eigen::AngleAxisd(angle, Vector3::UnitZ()).toRotationMatrix(); }

double yaw_of(const Eigen::Matrix3d& rotation) { return std::atan2(rotation(1, 0), rotation(0, 0)); }

Isometry3 look_at(const Vector3& eye, const Vector3& target, const Vector3& up) {
  const Vector3 z = (target - eye).normalized();
  Vector3 x = z.cross(up);  // right
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  x.normalize();
  const Vector3 y = z.cross(x);  // down
  Isometry3 X = Isometry3::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = eye;
  return X;
}

double rotation_angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

PoseDifference pose_difference(const Isometry3& a, const Isometry3& b) {
  return {(a.translation() - b.translation()).norm(), rotation_angle_between(a.linear(), b.linear())};
}

Isometry3 interpolate(const Isometry3& a, const Isometry3& b, double t) {
  Isometry3 out = Isometry3::Identity();
  out.translation() = (1.0 - t) * a.translation() + t * b.translation();
  out.linear() = Quaternion(a.linear()).slerp(t, Quaternion(b.linear())).toRotationMatrix();
  return out;
}

Quaternion average_rotation(const std::vector<Quaternion>& rotations, const std::vector<double>& weights) {
  Eigen::Matrix4d accumulator = Eigen::Matrix4d::Zero();
  for (size_t i = 0; i < rotations.size(); ++i) {
    const Eigen::Vector4d q = rotations[i].normalized().coeffs();
    const double w = weights.empty() ? 1.0 : weights[i];
    accumulator += w * q * q.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> solver(accumulator);
  const Eigen::Vector4d best = solver.eigenvectors().col(3);  // largest eigenvalue
  Quaternion mean(best(3), best(0), best(1), best(2));        // coeffs() order is x y z w
  return mean.normalized();
}

Isometry3 average_pose(const std::vector<Isometry3>& poses) {
  Isometry3 mean = Isometry3::Identity();
  if (poses.empty()) return mean;
  Vector3 translation = Vector3::Zero();
  std::vector<Quaternion> rotations;
  rotations.reserve(poses.size());
  for (const Isometry3& pose : poses) {
    translation += pose.translation();
    rotations.emplace_back(pose.linear());
  }
  mean.translation() = translation / static_cast<double>(poses.size());
  mean.linear() = average_rotation(rotations).toRotationMatrix();
  return mean;
}

double wrap_angle(double angle) {
  double wrapped = std::remainder(angle, 2.0 * M_PI);
  if (wrapped <= -M_PI) wrapped += 2.0 * M_PI;
  return wrapped;
}

}  // namespace proxfusion
