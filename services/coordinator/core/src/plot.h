#pragma once
// Drawing helpers the coordinator's report pictures share (private to the core): a blank canvas,
// captions, the base frame seen from above, and writing the PNG. OpenCV types, hence not in the
// public headers.
#include <opencv2/core.hpp>
#include <string>

#include "proxfusion/common/geometry.h"

namespace proxfusion::coordinator::plot {

const cv::Scalar kPaper(250, 250, 250);  // background (BGR)
const cv::Scalar kInk(30, 30, 30);       // titles
const cv::Scalar kSoftInk(60, 60, 60);   // legends
const cv::Scalar kGrid(225, 225, 225);

/// A width x height picture on the background colour.
cv::Mat canvas(int width, int height, const cv::Scalar& background = kPaper);

/// One line of text with its baseline starting at `at` (px); scale as OpenCV's font scale.
void caption(cv::Mat& image, const std::string& text, cv::Point at, double scale = 0.5,
             const cv::Scalar& colour = kInk);

/// The base frame from above, the way every top view of the reports is drawn: base x up the
/// picture, base y to the left; the point `centre` (m) at pixel `centre_px`, `px_per_m` pixels a
/// metre. Heights are ignored.
struct TopView {
  Vector3 centre = Vector3::Zero();
  double px_per_m = 1000.0;
  cv::Point centre_px;

  cv::Point operator()(const Vector3& p_Base) const {
    return cv::Point(static_cast<int>(centre_px.x - (p_Base.y() - centre.y()) * px_per_m),
                     static_cast<int>(centre_px.y - (p_Base.x() - centre.x()) * px_per_m));
  }
  int pixels(double metres) const { return static_cast<int>(metres * px_per_m); }
};

/// Writes `image` as a PNG. Throws std::runtime_error when it cannot.
void write_png(const cv::Mat& image, const std::string& path);

}  // namespace proxfusion::coordinator::plot
