// Reference data: the three real photos of libapriltag's own regression test
// (../shared/data/apriltag/, tag36h11, all id 0) with the corners that test expects.
//
// Detector settings: those of the library's test — quad_decimate = 1, refine_edges = false, and
// the library's defaults otherwise (quad_sigma 0, decode_sharpening 0.25, 2 bits corrected, one
// thread).
//
// Tolerance, per corner coordinate:
//  - JPEG decoded by libapriltag's own decoder (pjpeg), as the library's test does: 0.15 px, and
//    the median tag within 0.001 px. The library's test uses 0.1 px, but its expected corners
//    come from a newer upstream revision (1c21707a) than the installed Debian libapriltag 3.3.0:
//    45 of the 47 tags agree to 1e-4 px, two (at the image's clipped edge) differ by 0.106 and
//    0.140 px. The installed library's own C API gives those same numbers, so this is the
//    library version, not this wrapper.
//  - JPEG decoded by OpenCV/libjpeg (whose IDCT rounds differently; the service sees decoded
//    images, so this is the practical case): 0.25 px (measured worst 0.14 px).
#include <gtest/gtest.h>

#include <apriltag/common/image_u8.h>
#include <apriltag/common/pjpeg.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "proxfusion/artag_extrinsics/tag_detector.h"

namespace proxfusion::artag_extrinsics {
namespace {

struct Expected {
  int id;
  std::array<Eigen::Vector2d, 4> corners;
};

std::string data_path(const std::string& stem, const std::string& ext) {
  return std::string(PROXFUSION_SHARED_DATA_DIR) + "/apriltag/" + stem + ext;
}

// Lines "id, (x0 y0), (x1 y1), (x2 y2), (x3 y3)".
std::vector<Expected> read_expected(const std::string& path) {
  std::vector<Expected> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    Expected e;
    double v[8];
    if (std::sscanf(line.c_str(), "%d, (%lf %lf), (%lf %lf), (%lf %lf), (%lf %lf)", &e.id, &v[0], &v[1], &v[2], &v[3],
                    &v[4], &v[5], &v[6], &v[7]) != 9) {
      continue;
    }
    for (size_t i = 0; i < 4; ++i) e.corners[i] = Eigen::Vector2d(v[2 * i], v[2 * i + 1]);
    out.push_back(e);
  }
  return out;
}

cv::Mat decode_with_pjpeg(const std::string& path) {
  int error = 0;
  pjpeg_t* jpeg = pjpeg_create_from_file(path.c_str(), 0, &error);
  if (!jpeg) return {};
  image_u8_t* image = pjpeg_to_u8_baseline(jpeg);
  cv::Mat gray(image->height, image->width, CV_8UC1);
  for (int y = 0; y < image->height; ++y) std::memcpy(gray.ptr(y), image->buf + y * image->stride, image->width);
  image_u8_destroy(image);
  pjpeg_destroy(jpeg);
  return gray;
}

DetectorSettings reference_settings() {
  DetectorSettings s;
  s.family = "tag36h11";
  s.quad_decimate = 1.0;
  s.refine_edges = false;
  return s;
}

// Largest corner coordinate difference of the best-matching detection of each expected tag;
// infinity for an expected tag that was not found.
std::vector<double> match(const std::vector<Expected>& expected, const std::vector<TagDetection>& detections) {
  std::vector<double> worst;
  for (const Expected& e : expected) {
    double best = std::numeric_limits<double>::infinity();
    for (const TagDetection& d : detections) {
      if (d.id != e.id) continue;
      double w = 0.0;
      for (size_t i = 0; i < 4; ++i) w = std::max(w, (d.corners[i] - e.corners[i]).cwiseAbs().maxCoeff());
      best = std::min(best, w);
    }
    worst.push_back(best);
  }
  return worst;
}

class ReferencePhoto : public ::testing::TestWithParam<const char*> {};

TEST_P(ReferencePhoto, EveryExpectedTagIsFoundWithCornersWithinTheLibrarysTolerance) {
  const std::vector<Expected> expected = read_expected(data_path(GetParam(), ".txt"));
  ASSERT_FALSE(expected.empty());
  const cv::Mat gray = decode_with_pjpeg(data_path(GetParam(), ".jpg"));
  ASSERT_FALSE(gray.empty());
  TagDetector detector(reference_settings());
  const std::vector<TagDetection> detections = detector.detect(gray);
  EXPECT_EQ(detections.size(), expected.size());
  const std::vector<double> worst = match(expected, detections);
  double overall = 0.0;
  size_t within_library_tolerance = 0;
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_LE(worst[i], 0.15) << "expected tag " << i << " (line " << i + 1 << ")";
    overall = std::max(overall, worst[i]);
    if (worst[i] <= 0.1) ++within_library_tolerance;
  }
  std::vector<double> sorted = worst;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_LE(sorted[sorted.size() / 2], 0.001);
  std::printf("%s: %zu/%zu tags, %zu within 0.1 px, worst corner difference %.4f px (pjpeg decoding)\n", GetParam(),
              detections.size(), expected.size(), within_library_tolerance, overall);
}

TEST_P(ReferencePhoto, EveryExpectedTagIsFoundWhenOpenCvDecodesTheJpeg) {
  const std::vector<Expected> expected = read_expected(data_path(GetParam(), ".txt"));
  const cv::Mat gray = cv::imread(data_path(GetParam(), ".jpg"), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(gray.empty());
  TagDetector detector(reference_settings());
  const std::vector<TagDetection> detections = detector.detect(gray);
  const std::vector<double> worst = match(expected, detections);
  double overall = 0.0;
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_LE(worst[i], 0.25) << "expected tag " << i << " (line " << i + 1 << ")";
    overall = std::max(overall, worst[i]);
  }
  std::printf("%s: %zu/%zu tags, worst corner difference %.4f px (OpenCV decoding)\n", GetParam(), detections.size(),
              expected.size(), overall);
}

INSTANTIATE_TEST_SUITE_P(AprilTagTestData, ReferencePhoto,
                         ::testing::Values("33369213973_9d9bb4cc96_c", "34085369442_304b6bafd9_c",
                                           "34139872896_defdb2f8d9_c"),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           return "photo_" + std::string(info.param).substr(0, 11);
                         });

TEST(TagDetector, UnknownFamilyIsRefusedNamingTheKnownOnes) {
  DetectorSettings s;
  s.family = "tag99h99";
  try {
    TagDetector detector(s);
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("tag36h11"), std::string::npos);
  }
}

TEST(TagDetector, AnEmptyImageHasNoTags) {
  TagDetector detector(DetectorSettings{});
  EXPECT_TRUE(detector.detect(cv::Mat(480, 640, CV_8UC1, cv::Scalar(128))).empty());
}

}  // namespace
}  // namespace proxfusion::artag_extrinsics
