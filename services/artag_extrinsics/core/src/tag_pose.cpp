#include "proxfusion/artag_extrinsics/tag_pose.h"

#include <apriltag/apriltag.h>
#include <apriltag/apriltag_pose.h>

#include <cmath>
#include <cstdlib>
#include <new>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace proxfusion::artag_extrinsics {

const Eigen::Matrix3d& apriltag_to_tag_rotation() {
  static const Eigen::Matrix3d R = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  return R;
}

Isometry3 from_apriltag_frame(const Eigen::Matrix3d& R_CameraLibTag, const Eigen::Vector3d& p_CameraTag) {
  Isometry3 X = Isometry3::Identity();
  X.linear() = R_CameraLibTag * apriltag_to_tag_rotation();
  X.translation() = p_CameraTag;
  return X;
}

std::array<Vector3, 4> tag_corners(double tag_size) {
  const double h = tag_size / 2.0;
  return {Vector3(-h, -h, 0.0), Vector3(h, -h, 0.0), Vector3(h, h, 0.0), Vector3(-h, h, 0.0)};
}

Eigen::Vector2d project(const PinholeCamera& camera, const Vector3& p) {
  return {camera.fx * p.x() / p.z() + camera.cx, camera.fy * p.y() / p.z() + camera.cy};
}

namespace {

// Debian's libapriltag exports estimate_tag_pose but not the matd_* helpers. A matd_t is
// {nrows, ncols, data[]} allocated with calloc and released with free (that is all matd_create
// and matd_destroy do), so the matrices crossing the API are made and freed the same way here.
matd_t* new_matd(unsigned rows, unsigned cols) {
  auto* m = static_cast<matd_t*>(std::calloc(1, sizeof(matd_t) + sizeof(double) * rows * cols));
  if (!m) throw std::bad_alloc();
  m->nrows = rows;
  m->ncols = cols;
  return m;
}

bool has_distortion(const PinholeCamera& camera) {
  for (double k : camera.distortion) {
    if (k != 0.0) return true;
  }
  return false;
}

}  // namespace

std::array<Eigen::Vector2d, 4> ideal_corners(const TagDetection& detection, const PinholeCamera& camera) {
  std::array<Eigen::Vector2d, 4> corners;
  for (size_t i = 0; i < 4; ++i) corners[i] = detection.corners[i] + Eigen::Vector2d::Constant(kLibraryPixelOffset);
  if (!has_distortion(camera)) return corners;
  std::vector<cv::Point2d> in, out;
  for (const auto& c : corners) in.emplace_back(c.x(), c.y());
  const cv::Matx33d K(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  cv::undistortPoints(in, out, K, camera.distortion, cv::noArray(), K);
  for (size_t i = 0; i < 4; ++i) corners[i] = Eigen::Vector2d(out[i].x, out[i].y);
  return corners;
}

bool estimate_tag_pose(const TagDetection& detection, const PinholeCamera& camera, double tag_size, TagPose* pose) {
  const std::array<Eigen::Vector2d, 4> corners = ideal_corners(detection, camera);
  // A detection of our own making for the library: its corners are the ideal ones, and its
  // homography (ideal tag square (-1,1) (1,1) (1,-1) (-1,-1) -> corners, in that order) is fitted
  // to them, so the library's initial estimate agrees with the corners it refines on.
  std::vector<cv::Point2f> square = {{-1.f, 1.f}, {1.f, 1.f}, {1.f, -1.f}, {-1.f, -1.f}};
  std::vector<cv::Point2f> image;
  for (const auto& c : corners) image.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()));
  const cv::Mat H = cv::getPerspectiveTransform(square, image);
  apriltag_detection_t det{};
  det.H = new_matd(3, 3);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) MATD_EL(det.H, r, c) = H.at<double>(r, c);
  }
  for (int i = 0; i < 4; ++i) {
    det.p[i][0] = corners[static_cast<size_t>(i)].x();
    det.p[i][1] = corners[static_cast<size_t>(i)].y();
  }
  apriltag_detection_info_t info{&det, tag_size, camera.fx, camera.fy, camera.cx, camera.cy};
  apriltag_pose_t lib_pose{nullptr, nullptr};
  const double error = ::estimate_tag_pose(&info, &lib_pose);
  std::free(det.H);
  if (!lib_pose.R || !lib_pose.t) {
    std::free(lib_pose.R);
    std::free(lib_pose.t);
    return false;
  }
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = MATD_EL(lib_pose.R, r, c);
    t(r) = MATD_EL(lib_pose.t, r, 0);
  }
  std::free(lib_pose.R);
  std::free(lib_pose.t);
  if (!R.allFinite() || !t.allFinite() || !(t.z() > 0.0)) return false;
  // Orthogonal iteration returns a rotation up to round-off; re-orthonormalise.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0.0) return false;

  pose->X_CameraTag = from_apriltag_frame(R, t);
  pose->object_space_error = error;
  double sum = 0.0;
  const auto model = tag_corners(tag_size);
  for (size_t i = 0; i < 4; ++i) sum += (project(camera, pose->X_CameraTag * model[i]) - corners[i]).squaredNorm();
  pose->reprojection_error_px = std::sqrt(sum / 4.0);
  const Vector3 normal = pose->X_CameraTag.linear().col(2);
  const Vector3 to_camera = -pose->X_CameraTag.translation().normalized();
  pose->view_angle = std::acos(std::clamp(normal.dot(to_camera), -1.0, 1.0));
  return true;
}

}  // namespace proxfusion::artag_extrinsics
