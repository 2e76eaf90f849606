#pragma once
// Synthetic images of an AprilTag at a known pose, for tests and benchmarks while (or besides)
// the simulator: libapriltag's own bitmap of the tag, mapped through an ideal pinhole by a
// homography, area-sampled (supersampling), then blurred and given sensor noise.
//
// Geometry follows the project's tag frame (tag_detector.h) and the ROS pixel convention
// (pixel centres at integer coordinates), so a correct detector + pose estimator recovers
// X_CameraTag exactly up to the image's own noise.
#include <cstdint>
#include <opencv2/core/mat.hpp>

#include "proxfusion/artag_extrinsics/tag_pose.h"

namespace proxfusion::artag_extrinsics::testing {

struct TagTarget {
  std::string family = "tag36h11";
  int id = 0;
  double tag_size = 0.06;  ///< edge of the black square (m)
  /// White paper around the black square, in cells (libapriltag's bitmap carries 1).
  int white_margin_cells = 2;
};

struct RenderOptions {
  int width = 640;
  int height = 480;
  int supersample = 8;         ///< samples per pixel along each axis
  double blur_sigma_px = 0.5;  ///< optics (Gaussian, px); 0 for none
  double noise_sigma = 2.0;    ///< grey levels of additive Gaussian noise; 0 for none
  uint32_t seed = 1;
  uint8_t white = 220;  ///< printed white and black, as the camera sees them
  uint8_t black = 25;
  cv::Vec3b background{90, 110, 100};  ///< R G B of everything that is not the tag's paper
};

/// Renders the tag at X_CameraTag into an RGB image (CV_8UC3, R G B). A tag facing away from the
/// camera, or behind it, is not drawn.
cv::Mat render_tag(const TagTarget& tag, const Isometry3& X_CameraTag, const PinholeCamera& camera,
                   const RenderOptions& options = {});
/// Draws the tag into an existing RGB image (several tags, or a tag on a given background).
void draw_tag(cv::Mat& rgb, const TagTarget& tag, const Isometry3& X_CameraTag, const PinholeCamera& camera,
              const RenderOptions& options = {});
/// Blur and noise of `options` applied to a finished RGB image.
void apply_sensor_effects(cv::Mat& rgb, const RenderOptions& options);

/// True pixel positions (ROS convention) of the black square's corners, in libapriltag's order.
std::array<Eigen::Vector2d, 4> true_corners(const TagTarget& tag, const Isometry3& X_CameraTag,
                                            const PinholeCamera& camera);

}  // namespace proxfusion::artag_extrinsics::testing
