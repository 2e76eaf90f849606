#include "plot.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace proxfusion::coordinator::plot {

cv::Mat canvas(int width, int height, const cv::Scalar& background) {
  return cv::Mat(height, width, CV_8UC3, background);
}

void caption(cv::Mat& image, const std::string& text, cv::Point at, double scale, const cv::Scalar& colour) {
  cv::putText(image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

void write_png(const cv::Mat& image, const std::string& path) {
  if (!cv::imwrite(path, image)) throw std::runtime_error("cannot write " + path);
}

}  // namespace proxfusion::coordinator::plot
