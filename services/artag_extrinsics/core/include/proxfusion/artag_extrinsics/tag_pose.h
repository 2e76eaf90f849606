#pragma once
// Tag pose from a detection and the camera intrinsics, in the project's tag frame
// (tag_detector.h) and the camera's optical frame (z forward, x right, y down).
#include <array>
#include <vector>

#include "proxfusion/artag_extrinsics/tag_detector.h"
#include "proxfusion/common/geometry.h"

namespace proxfusion::artag_extrinsics {

/// Pinhole camera of the colour image, ROS / OpenCV pixel convention (pixel centres at integer
/// coordinates; CameraInfo's k). `distortion`: plumb_bob k1 k2 p1 p2 k3, empty or zeros for none.
struct PinholeCamera {
  double fx = 570.3;
  double fy = 570.3;
  double cx = 319.5;
  double cy = 239.5;
  std::vector<double> distortion;
};

/// The rotation from libapriltag's tag frame (+x right, +y down, +z into the tag) to the
/// project's (+x right, +y up, +z out of the face): half a turn about x. X_LibTag_Tag.
const Eigen::Matrix3d& apriltag_to_tag_rotation();

/// X_CameraTag in the project's tag frame from libapriltag's estimate (R, t of its own tag frame
/// in the camera frame): the same origin, axes turned by apriltag_to_tag_rotation().
Isometry3 from_apriltag_frame(const Eigen::Matrix3d& R_CameraLibTag, const Eigen::Vector3d& p_CameraTag);

/// Corners of the black square in the tag frame (z = 0), in the library's detection order:
/// (-s/2, -s/2), (s/2, -s/2), (s/2, s/2), (-s/2, s/2) — bottom-left, bottom-right, top-right,
/// top-left. `tag_size` is the edge of the black square (m).
std::array<Vector3, 4> tag_corners(double tag_size);

/// Projects a camera-frame point through the ideal pinhole (no distortion), ROS pixel convention.
Eigen::Vector2d project(const PinholeCamera& camera, const Vector3& p_Camera);

struct TagPose {
  Isometry3 X_CameraTag = Isometry3::Identity();
  double reprojection_error_px = 0.0;  ///< RMS over the four corners, on the undistorted image
  double view_angle = 0.0;             ///< rad, between the tag's +z and the ray from the tag to the camera
  double object_space_error = 0.0;     ///< libapriltag's (m^2)
};

/// The detection's corners in the ROS pixel convention with lens distortion removed.
std::array<Eigen::Vector2d, 4> ideal_corners(const TagDetection& detection, const PinholeCamera& camera);

/// libapriltag's estimate_tag_pose (homography, then orthogonal iteration, the better of the two
/// local minima) on the ideal corners, converted to the project's tag frame. Returns false when
/// the library gives no finite pose.
bool estimate_tag_pose(const TagDetection& detection, const PinholeCamera& camera, double tag_size, TagPose* pose);

}  // namespace proxfusion::artag_extrinsics
