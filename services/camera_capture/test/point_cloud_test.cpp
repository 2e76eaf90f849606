#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "proxfusion/camera_capture/point_cloud.h"

namespace proxfusion::camera_capture {
namespace {

struct Point {
  float x, y, z, rgb;
};

Point point_at(const std::vector<uint8_t>& buffer, int width, int u, int v) {
  Point p;
  std::memcpy(
      &p, buffer.data() + (static_cast<size_t>(v) * static_cast<size_t>(width) + static_cast<size_t>(u)) * kPointStep,
      sizeof p);
  return p;
}

uint32_t bits_of(float value) {
  uint32_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

RgbdImage make_images(const Intrinsics& k, uint16_t depth_mm) {
  RgbdImage images;
  images.color = cv::Mat(static_cast<int>(k.height), static_cast<int>(k.width), CV_8UC3, cv::Scalar(10, 20, 30));
  images.depth = cv::Mat(static_cast<int>(k.height), static_cast<int>(k.width), CV_16UC1, cv::Scalar(depth_mm));
  return images;
}

TEST(PackRgb, StoresRedGreenBlueInTheLowThreeBytesLikePcl) {
  EXPECT_EQ(bits_of(pack_rgb(0x12, 0x34, 0x56)), 0x00123456u);
  EXPECT_EQ(bits_of(pack_rgb(255, 0, 0)), 0x00FF0000u);
  EXPECT_EQ(bits_of(pack_rgb(0, 0, 255)), 0x000000FFu);
}

TEST(DepthToXyzrgb, BackProjectsEachPixelThroughThePinholeAndReprojectsOntoIt) {
  Intrinsics k;
  k.width = 64;
  k.height = 48;
  k.fx = 50.0;
  k.fy = 55.0;
  k.cx = 31.5;
  k.cy = 23.5;
  RgbdImage images = make_images(k, 0);
  for (int v = 0; v < 48; ++v) {
    for (int u = 0; u < 64; ++u) images.depth.at<uint16_t>(v, u) = static_cast<uint16_t>(500 + 10 * u + v);
  }
  images.color.at<cv::Vec3b>(7, 9) = cv::Vec3b(200, 100, 50);
  std::vector<uint8_t> buffer(64 * 48 * kPointStep);
  EXPECT_EQ(depth_to_xyzrgb(images, k, buffer.data()), 64u * 48u);
  for (int v = 0; v < 48; v += 5) {
    for (int u = 0; u < 64; u += 7) {
      const Point p = point_at(buffer, 64, u, v);
      const double z = (500 + 10 * u + v) * 0.001;
      EXPECT_NEAR(p.z, z, 1e-6);
      // Projecting the point back gives its pixel.
      EXPECT_NEAR(k.fx * p.x / p.z + k.cx, u, 1e-3);
      EXPECT_NEAR(k.fy * p.y / p.z + k.cy, v, 1e-3);
    }
  }
  EXPECT_EQ(bits_of(point_at(buffer, 64, 9, 7).rgb), 0x00C86432u);
  EXPECT_EQ(bits_of(point_at(buffer, 64, 0, 0).rgb), 0x000A141Eu);
}

TEST(DepthToXyzrgb, PixelsWithoutDepthBecomeNanAndKeepTheirColour) {
  Intrinsics k;
  k.width = 8;
  k.height = 4;
  RgbdImage images = make_images(k, 1000);
  images.depth.at<uint16_t>(2, 3) = 0;
  std::vector<uint8_t> buffer(8 * 4 * kPointStep);
  EXPECT_EQ(depth_to_xyzrgb(images, k, buffer.data()), 31u);
  const Point hole = point_at(buffer, 8, 3, 2);
  EXPECT_TRUE(std::isnan(hole.x) && std::isnan(hole.y) && std::isnan(hole.z));
  EXPECT_EQ(bits_of(hole.rgb), 0x000A141Eu);
  EXPECT_NEAR(point_at(buffer, 8, 4, 2).z, 1.0f, 1e-6);
}

TEST(DepthToXyzrgb, UsesTheDepthScale) {
  Intrinsics k;
  k.width = 2;
  k.height = 2;
  k.depth_scale = 0.0001;  // 100 um units
  RgbdImage images = make_images(k, 12345);
  std::vector<uint8_t> buffer(4 * kPointStep);
  depth_to_xyzrgb(images, k, buffer.data());
  EXPECT_NEAR(point_at(buffer, 2, 1, 1).z, 1.2345f, 1e-6);
}

TEST(Validate, RejectsZeroOrNonFiniteIntrinsicsAndImagesOfAnotherSize) {
  Intrinsics k;
  EXPECT_EQ(validate(k), "");
  Intrinsics zero = k;
  zero.fx = 0.0;
  EXPECT_NE(validate(zero), "");
  Intrinsics nan = k;
  nan.cy = std::nan("");
  EXPECT_NE(validate(nan), "");
  Intrinsics empty = k;
  empty.width = 0;
  EXPECT_NE(validate(empty), "");

  RgbdImage images = make_images(k, 1000);
  EXPECT_EQ(validate(images, k), "");
  RgbdImage small = images;
  small.depth = cv::Mat(10, 10, CV_16UC1);
  EXPECT_NE(validate(small, k).find("depth is 10x10"), std::string::npos);
  RgbdImage wrong_type = images;
  wrong_type.depth = cv::Mat(480, 640, CV_32FC1);
  EXPECT_NE(validate(wrong_type, k), "");
}

}  // namespace
}  // namespace proxfusion::camera_capture
