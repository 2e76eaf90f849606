// The tag frame convention (tag_detector.h) and the conversion from libapriltag's own pose frame,
// checked on images rendered against the convention: the printed bitmap's right is +x, its up
// is +y, +z comes out of the face towards the camera.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "proxfusion/artag_extrinsics/testing/tag_render.h"

namespace proxfusion::artag_extrinsics {
namespace {

using testing::RenderOptions;
using testing::TagTarget;

// Tag facing the camera upright: +z towards the camera (-z optical), +y up (-y optical).
const Eigen::Matrix3d kFacing = Eigen::AngleAxisd(M_PI, Vector3::UnitX()).toRotationMatrix();

RenderOptions clean() {
  RenderOptions o;
  o.noise_sigma = 0.0;
  o.blur_sigma_px = 0.0;
  return o;
}

struct Seen {
  TagDetection detection;
  TagPose pose;
};

Seen see(const Isometry3& X_CameraTag, const TagTarget& tag = {}, const PinholeCamera& camera = {}) {
  const cv::Mat rgb = testing::render_tag(tag, X_CameraTag, camera, clean());
  cv::Mat gray;
  cv::cvtColor(rgb, gray, cv::COLOR_RGB2GRAY);
  TagDetector detector(DetectorSettings{});
  const auto detections = detector.detect(gray);
  EXPECT_EQ(detections.size(), 1u);
  Seen seen;
  if (detections.empty()) return seen;
  seen.detection = detections[0];
  EXPECT_TRUE(estimate_tag_pose(seen.detection, camera, tag.tag_size, &seen.pose));
  return seen;
}

TEST(TagFrame, TheConversionFromLibapriltagIsHalfATurnAboutX) {
  const Eigen::Matrix3d& R = apriltag_to_tag_rotation();
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_TRUE(R.isApprox(Eigen::AngleAxisd(M_PI, Vector3::UnitX()).toRotationMatrix(), 1e-12));
  // libapriltag's frame of a tag facing the camera upright is the camera's own axes (x right,
  // y down, z into the tag): in the project's frame that is x right, y up, z towards the camera.
  const Isometry3 X = from_apriltag_frame(Eigen::Matrix3d::Identity(), Vector3(0.1, 0.2, 1.0));
  EXPECT_TRUE(X.linear().isApprox(kFacing, 1e-12));
  EXPECT_TRUE(X.translation().isApprox(Vector3(0.1, 0.2, 1.0)));
}

TEST(TagFrame, AnUprightTagFacingTheCameraHasXRightYUpAndZTowardsTheCamera) {
  Isometry3 X_CameraTag = Isometry3::Identity();
  X_CameraTag.linear() = kFacing;
  X_CameraTag.translation() = Vector3(0.02, -0.01, 0.5);
  const Seen seen = see(X_CameraTag);
  // Facing the camera is the worst-conditioned view for rotation (a degree of tilt changes the
  // corners by hundredths of a pixel): a few degrees here, while a wrong axis would be 180.
  EXPECT_LT(pose_difference(seen.pose.X_CameraTag, X_CameraTag).translation, 0.002);
  EXPECT_LT(pose_difference(seen.pose.X_CameraTag, X_CameraTag).rotation, 5.0 * M_PI / 180.0);
  const Eigen::Matrix3d R = seen.pose.X_CameraTag.linear();
  EXPECT_GT(R.col(0).x(), 0.99);   // +x of the tag: image right (+x optical)
  EXPECT_LT(R.col(1).y(), -0.99);  // +y of the tag: image up (-y optical)
  EXPECT_LT(R.col(2).z(), -0.99);  // +z of the tag: towards the camera
  EXPECT_LT(seen.pose.view_angle, 0.1);
}

TEST(TagFrame, TheLibrarysCornerOrderIsBottomLeftBottomRightTopRightTopLeftOfThePrintedTag) {
  Isometry3 X_CameraTag = Isometry3::Identity();
  X_CameraTag.linear() = kFacing;
  X_CameraTag.translation() = Vector3(0.0, 0.0, 0.5);
  const Seen seen = see(X_CameraTag);
  const auto& c = seen.detection.corners;
  // Image coordinates: x right, y down.
  EXPECT_LT(c[0].x(), c[1].x());  // 0 bottom-left, 1 bottom-right
  EXPECT_GT(c[0].y(), c[3].y());  // 3 above 0
  EXPECT_GT(c[1].y(), c[2].y());  // 2 above 1
  EXPECT_LT(c[3].x(), c[2].x());  // 3 top-left, 2 top-right
  // And they are where tag_corners() projects, in the same order.
  const auto truth = testing::true_corners(TagTarget{}, X_CameraTag, PinholeCamera{});
  const auto ideal = ideal_corners(seen.detection, PinholeCamera{});
  for (size_t i = 0; i < 4; ++i) EXPECT_LT((ideal[i] - truth[i]).norm(), 0.3) << i;
}

TEST(TagFrame, LibraryCornersAreHalfAPixelFromTheRosPixelConvention) {
  // libapriltag puts pixel centres at +0.5; CameraInfo's cx, cy put them at integers. Over many
  // clean renders the detected corners sit +0.5 px from the true ones in both axes.
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int n = 0;
  for (int k = 0; k < 12; ++k) {
    Isometry3 X = Isometry3::Identity();
    X.linear() = kFacing * Eigen::AngleAxisd(0.3 * k, Vector3::UnitZ()).toRotationMatrix() *
                 Eigen::AngleAxisd(0.25, Vector3(std::cos(k), std::sin(k), 0.0)).toRotationMatrix();
    X.translation() = Vector3(0.01 * (k - 6), 0.005 * (k - 6), 0.45 + 0.01 * k);
    const Seen seen = see(X);
    const auto truth = testing::true_corners(TagTarget{}, X, PinholeCamera{});
    for (size_t i = 0; i < 4; ++i, ++n) sum += seen.detection.corners[i] - truth[i];
  }
  const Eigen::Vector2d mean = sum / n;
  EXPECT_NEAR(mean.x(), -kLibraryPixelOffset, 0.05);
  EXPECT_NEAR(mean.y(), -kLibraryPixelOffset, 0.05);
}

TEST(TagFrame, TurningTheTagAboutItsNormalTurnsTheEstimateTheSameWay) {
  for (double roll : {M_PI / 2.0, -M_PI / 2.0, M_PI, 0.4}) {
    Isometry3 X = Isometry3::Identity();
    X.linear() = kFacing * Eigen::AngleAxisd(roll, Vector3::UnitZ()).toRotationMatrix();
    X.translation() = Vector3(0.0, 0.0, 0.6);
    const Seen seen = see(X);
    EXPECT_LT(pose_difference(seen.pose.X_CameraTag, X).rotation, 2.0 * M_PI / 180.0) << "roll " << roll;
  }
}

TEST(TagFrame, TiltingTheTagIsRecoveredWithItsSign) {
  // The tag's top turned away from the camera (about its +x) and its right side turned towards it
  // (about its +y): a mirrored frame would get one of the two signs wrong.
  for (int a = 0; a < 2; ++a) {
    const Vector3 axis = a == 0 ? Vector3::UnitX() : Vector3::UnitY();
    for (double tilt : {0.5, -0.5}) {
      Isometry3 X = Isometry3::Identity();
      X.linear() = kFacing * Eigen::AngleAxisd(tilt, axis).toRotationMatrix();
      X.translation() = Vector3(0.0, 0.0, 0.5);
      const Seen seen = see(X);
      EXPECT_LT(pose_difference(seen.pose.X_CameraTag, X).rotation, 2.0 * M_PI / 180.0)
          << "axis " << axis.transpose() << " tilt " << tilt;
      EXPECT_NEAR(seen.pose.view_angle, std::abs(tilt), 0.03);
    }
  }
}

TEST(TagFrame, TheBitmapHasItsBlackSquareInsideAWhiteBorder) {
  const TagLayout layout = tag_layout("tag36h11");
  EXPECT_EQ(layout.total_width, 10);
  EXPECT_EQ(layout.width_at_border, 8);
  const cv::Mat bitmap = tag_bitmap("tag36h11", 0);
  ASSERT_EQ(bitmap.rows, 10);
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(bitmap.at<uint8_t>(0, i), 255);
    EXPECT_EQ(bitmap.at<uint8_t>(9, i), 255);
  }
  for (int i = 1; i < 9; ++i) {
    EXPECT_EQ(bitmap.at<uint8_t>(1, i), 0);
    EXPECT_EQ(bitmap.at<uint8_t>(i, 8), 0);
  }
  EXPECT_THROW(tag_bitmap("tag36h11", 100000), std::invalid_argument);
}

TEST(TagPose, LensDistortionIsRemovedFromTheCornersBeforeThePose) {
  PinholeCamera camera;
  camera.distortion = {0.1, -0.05, 0.0, 0.0, 0.0};
  TagDetection detection;
  detection.id = 0;
  // Corners placed where the distorted camera would image them.
  Isometry3 X = Isometry3::Identity();
  X.linear() = kFacing;
  X.translation() = Vector3(0.15, 0.1, 0.6);
  const auto truth = testing::true_corners(TagTarget{}, X, PinholeCamera{});
  std::vector<cv::Point3d> rays;
  for (const auto& t : truth) rays.emplace_back((t.x() - camera.cx) / camera.fx, (t.y() - camera.cy) / camera.fy, 1.0);
  for (size_t i = 0; i < 4; ++i) {
    const double x = rays[i].x, y = rays[i].y, r2 = x * x + y * y;
    const double k = 1.0 + 0.1 * r2 - 0.05 * r2 * r2;
    detection.corners[i] = Eigen::Vector2d(camera.fx * x * k + camera.cx, camera.fy * y * k + camera.cy) -
                           Eigen::Vector2d::Constant(kLibraryPixelOffset);
  }
  TagPose pose;
  ASSERT_TRUE(estimate_tag_pose(detection, camera, 0.06, &pose));
  EXPECT_LT(pose_difference(pose.X_CameraTag, X).translation, 1e-4);
  EXPECT_LT(pose.reprojection_error_px, 1e-3);
}

}  // namespace
}  // namespace proxfusion::artag_extrinsics
