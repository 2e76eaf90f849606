#pragma once
// Conversions between the IDL message types and the core types (Eigen, stamps). Adapters use
// these; core libraries never see an IDL type.
#include <string>

#include "proxfusion/common/geometry.h"
#include "proxfusion/common/time.h"
#include "proxfusion_idl_types.h"

namespace proxfusion::msgs {

StampNs to_stamp(const builtin_interfaces::msg::Time& time);
builtin_interfaces::msg::Time to_time(StampNs stamp);
std_msgs::msg::Header make_header(StampNs stamp, const std::string& frame_id);

Vector3 to_eigen(const geometry_msgs::msg::Point& point);
Vector3 to_eigen(const geometry_msgs::msg::Vector3& vector);
Quaternion to_eigen(const geometry_msgs::msg::Quaternion& quaternion);
Isometry3 to_eigen(const geometry_msgs::msg::Pose& pose);
Isometry3 to_eigen(const geometry_msgs::msg::Transform& transform);

geometry_msgs::msg::Point to_point(const Vector3& point);
geometry_msgs::msg::Vector3 to_vector3(const Vector3& vector);
geometry_msgs::msg::Quaternion to_quaternion(const Quaternion& quaternion);
geometry_msgs::msg::Pose to_pose(const Isometry3& pose);
geometry_msgs::msg::Transform to_transform(const Isometry3& pose);
/// X_parent_child as a TransformStamped.
geometry_msgs::msg::TransformStamped to_transform_stamped(const Isometry3& X_parent_child, StampNs stamp,
                                                          const std::string& parent, const std::string& child);

/// True when every component is finite and the quaternion has a norm near 1 (|n - 1| < 1e-3).
bool is_valid(const geometry_msgs::msg::Pose& pose);
bool is_valid(const geometry_msgs::msg::Transform& transform);

}  // namespace proxfusion::msgs
