#include "proxfusion/artag_extrinsics/testing/tag_render.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

namespace proxfusion::artag_extrinsics::testing {

std::array<Eigen::Vector2d, 4> true_corners(const TagTarget& tag, const Isometry3& X_CameraTag,
                                            const PinholeCamera& camera) {
  std::array<Eigen::Vector2d, 4> out;
  const auto model = tag_corners(tag.tag_size);
  for (size_t i = 0; i < 4; ++i) out[i] = project(camera, X_CameraTag * model[i]);
  return out;
}

void draw_tag(cv::Mat& rgb, const TagTarget& tag, const Isometry3& X_CameraTag, const PinholeCamera& camera,
              const RenderOptions& options) {
  // Facing away or behind: nothing to see.
  const Vector3 normal = X_CameraTag.linear().col(2);
  if (X_CameraTag.translation().z() <= 0.0 || normal.dot(-X_CameraTag.translation()) <= 0.0) return;

  // The printed tag: libapriltag's bitmap (1 px per cell), extra white margin, grey levels.
  const TagLayout layout = tag_layout(tag.family);
  const cv::Mat bitmap = tag_bitmap(tag.family, tag.id);
  const int own_margin = (layout.total_width - layout.width_at_border) / 2;
  const int extra = std::max(0, tag.white_margin_cells - own_margin);
  cv::Mat paper;
  cv::copyMakeBorder(bitmap, paper, extra, extra, extra, extra, cv::BORDER_CONSTANT, cv::Scalar(255));
  paper.convertTo(paper, CV_8UC1, (options.white - options.black) / 255.0, options.black);
  const int n = paper.cols;
  const double cell = tag.tag_size / layout.width_at_border;  // m per cell

  // Bounding box of the paper in the image (1x pixels), clipped to the image.
  const double half = n * cell / 2.0;
  double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
  for (const Vector3& corner :
       {Vector3(-half, -half, 0), Vector3(half, -half, 0), Vector3(half, half, 0), Vector3(-half, half, 0)}) {
    const Vector3 p = X_CameraTag * corner;
    if (p.z() <= 1e-6) return;  // paper crosses the camera plane: not a case the tests need
    const Eigen::Vector2d px = project(camera, p);
    u0 = std::min(u0, px.x());
    v0 = std::min(v0, px.y());
    u1 = std::max(u1, px.x());
    v1 = std::max(v1, px.y());
  }
  const int x0 = std::max(0, static_cast<int>(std::floor(u0)) - 2);
  const int y0 = std::max(0, static_cast<int>(std::floor(v0)) - 2);
  const int x1 = std::min(rgb.cols, static_cast<int>(std::ceil(u1)) + 3);
  const int y1 = std::min(rgb.rows, static_cast<int>(std::ceil(v1)) + 3);
  if (x1 <= x0 || y1 <= y0) return;

  // Homography from paper pixel coordinates (OpenCV: pixel c's centre at c) to the supersampled
  // region of interest:
  //   paper (sx, sy) -> cells (sx + 0.5, sy + 0.5) -> tag frame x = (cx - n/2) cell, y = (n/2 - cy) cell
  //   -> camera K [r1 r2 t] -> image (u, v) -> supersampled U = S (u - x0 + 0.5) - 0.5.
  const int S = std::max(1, options.supersample);
  Eigen::Matrix3d A;
  A << cell, 0.0, (0.5 - n / 2.0) * cell, 0.0, -cell, (n / 2.0 - 0.5) * cell, 0.0, 0.0, 1.0;
  Eigen::Matrix3d Rt;
  Rt.col(0) = X_CameraTag.linear().col(0);
  Rt.col(1) = X_CameraTag.linear().col(1);
  Rt.col(2) = X_CameraTag.translation();
  Eigen::Matrix3d K;
  K << camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0;
  Eigen::Matrix3d T;
  T << S, 0.0, S * (0.5 - x0) - 0.5, 0.0, S, S * (0.5 - y0) - 0.5, 0.0, 0.0, 1.0;
  const Eigen::Matrix3d H = T * K * Rt * A;
  cv::Mat Hcv(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) Hcv.at<double>(r, c) = H(r, c);
  }
  const cv::Size big((x1 - x0) * S, (y1 - y0) * S);
  cv::Mat tag_big, mask_big;
  cv::warpPerspective(paper, tag_big, Hcv, big, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::warpPerspective(cv::Mat(paper.size(), CV_8UC1, cv::Scalar(255)), mask_big, Hcv, big, cv::INTER_NEAREST,
                      cv::BORDER_CONSTANT, cv::Scalar(0));
  // Area sampling: each pixel is the mean of its S x S samples; the mask's mean is the coverage.
  cv::Mat tag_small, mask_small;
  cv::Mat tag_f, mask_f;
  tag_big.convertTo(tag_f, CV_32F);
  mask_big.convertTo(mask_f, CV_32F, 1.0 / 255.0);
  cv::resize(tag_f, tag_small, cv::Size(x1 - x0, y1 - y0), 0, 0, cv::INTER_AREA);
  cv::resize(mask_f, mask_small, cv::Size(x1 - x0, y1 - y0), 0, 0, cv::INTER_AREA);
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      const float a = mask_small.at<float>(y - y0, x - x0);
      if (a <= 0.0f) continue;
      const float grey = tag_small.at<float>(y - y0, x - x0);  // premultiplied by coverage
      cv::Vec3b& out = rgb.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) out[c] = cv::saturate_cast<uint8_t>(grey + (1.0f - a) * out[c]);
    }
  }
}

void apply_sensor_effects(cv::Mat& rgb, const RenderOptions& options) {
  if (options.blur_sigma_px > 0.0) cv::GaussianBlur(rgb, rgb, cv::Size(0, 0), options.blur_sigma_px);
  if (options.noise_sigma > 0.0) {
    std::mt19937 rng(options.seed);
    std::normal_distribution<float> noise(0.0f, static_cast<float>(options.noise_sigma));
    for (int y = 0; y < rgb.rows; ++y) {
      cv::Vec3b* row = rgb.ptr<cv::Vec3b>(y);
      for (int x = 0; x < rgb.cols; ++x) {
        for (int c = 0; c < 3; ++c) row[x][c] = cv::saturate_cast<uint8_t>(row[x][c] + noise(rng));
      }
    }
  }
}

cv::Mat render_tag(const TagTarget& tag, const Isometry3& X_CameraTag, const PinholeCamera& camera,
                   const RenderOptions& options) {
  cv::Mat rgb(options.height, options.width, CV_8UC3,
              cv::Scalar(options.background[0], options.background[1], options.background[2]));
  draw_tag(rgb, tag, X_CameraTag, camera, options);
  apply_sensor_effects(rgb, options);
  return rgb;
}

}  // namespace proxfusion::artag_extrinsics::testing
