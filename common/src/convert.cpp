#include "proxfusion/msgs/convert.h"

#include <cmath>

namespace proxfusion::msgs {

StampNs to_stamp(const builtin_interfaces::msg::Time& time) {
  return static_cast<StampNs>(time.sec()) * kNsPerSecond + static_cast<StampNs>(time.nanosec());
}

builtin_interfaces::msg::Time to_time(StampNs stamp) {
  builtin_interfaces::msg::Time time;
  StampNs sec = stamp / kNsPerSecond;
  StampNs nsec = stamp % kNsPerSecond;
  if (nsec < 0) {  // floor division for stamps before the epoch
    nsec += kNsPerSecond;
    sec -= 1;
  }
  time.sec(static_cast<int32_t>(sec));
  time.nanosec(static_cast<uint32_t>(nsec));
  return time;
}

std_msgs::msg::Header make_header(StampNs stamp, const std::string& frame_id) {
  std_msgs::msg::Header header;
  header.stamp(to_time(stamp));
  header.frame_id(frame_id);
  return header;
}

Vector3 to_eigen(const geometry_msgs::msg::Point& point) { return {point.x(), point.y(), point.z()}; }
Vector3 to_eigen(const geometry_msgs::msg::Vector3& vector) { return {vector.x(), vector.y(), vector.z()}; }
Quaternion to_eigen(const geometry_msgs::msg::Quaternion& q) { return Quaternion(q.w(), q.x(), q.y(), q.z()); }

Isometry3 to_eigen(const geometry_msgs::msg::Pose& pose) {
  return make_pose(to_eigen(pose.position()), to_eigen(pose.orientation()));
}

Isometry3 to_eigen(const geometry_msgs::msg::Transform& transform) {
  return make_pose(to_eigen(transform.translation()), to_eigen(transform.rotation()));
}

geometry_msgs::msg::Point to_point(const Vector3& p) {
  geometry_msgs::msg::Point out;
  out.x(p.x());
  out.y(p.y());
  out.z(p.z());
  return out;
}

geometry_msgs::msg::Vector3 to_vector3(const Vector3& v) {
  geometry_msgs::msg::Vector3 out;
  out.x(v.x());
  out.y(v.y());
  out.z(v.z());
  return out;
}

geometry_msgs::msg::Quaternion to_quaternion(const Quaternion& q) {
  const Quaternion n = q.normalized();
  geometry_msgs::msg::Quaternion out;
  out.w(n.w());
  out.x(n.x());
  out.y(n.y());
  out.z(n.z());
  return out;
}

geometry_msgs::msg::Pose to_pose(const Isometry3& pose) {
  geometry_msgs::msg::Pose out;
  out.position(to_point(pose.translation()));
  out.orientation(to_quaternion(Quaternion(pose.linear())));
  return out;
}

geometry_msgs::msg::Transform to_transform(const Isometry3& pose) {
  geometry_msgs::msg::Transform out;
  out.translation(to_vector3(pose.translation()));
  out.rotation(to_quaternion(Quaternion(pose.linear())));
  return out;
}

geometry_msgs::msg::TransformStamped to_transform_stamped(const Isometry3& X_parent_child, StampNs stamp,
                                                          const std::string& parent, const std::string& child) {
  geometry_msgs::msg::TransformStamped out;
  out.header(make_header(stamp, parent));
  out.child_frame_id(child);
  out.transform(to_transform(X_parent_child));
  return out;
}

namespace {
bool finite_unit(const geometry_msgs::msg::Quaternion& q) {
  const double n = std::sqrt(q.w() * q.w() + q.x() * q.x() + q.y() * q.y() + q.z() * q.z());
  return std::isfinite(n) && std::abs(n - 1.0) < 1e-3;
}
}  // namespace

bool is_valid(const geometry_msgs::msg::Pose& pose) {
  const auto& p = pose.position();
  return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()) && finite_unit(pose.orientation());
}

bool is_valid(const geometry_msgs::msg::Transform& transform) {
  const auto& t = transform.translation();
  return std::isfinite(t.x()) && std::isfinite(t.y()) && std::isfinite(t.z()) && finite_unit(transform.rotation());
}

}  // namespace proxfusion::msgs
