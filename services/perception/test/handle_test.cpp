// Vision handle detection on hand-made points: a visible half-cylinder with or without a handle.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "proxfusion/perception/handle.h"

namespace proxfusion::perception {
namespace {

constexpr double kRadius = 0.04, kHeight = 0.08;
const Vector3 kAxis(0.6, 0.1, 0.0);  // table z = 0, base frame
const Vector3 kEye(1.4, 0.0, 0.65);  // the camera

Plane table() {
  Plane p;
  p.normal = Vector3::UnitZ();
  p.offset = 0;
  return p;
}

// The side of the body facing the camera (plus a little noise), and optionally a handle block at
// `handle_angle` about +z: points from R + 5 mm to R + 25 mm, from 2 to 6 cm high.
Points mug(bool with_handle, double handle_angle, bool lip = false) {
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0, 0.001);
  Points points;
  const double facing = std::atan2(kEye.y() - kAxis.y(), kEye.x() - kAxis.x());
  for (double a = facing - 1.4; a <= facing + 1.4; a += 0.05) {
    for (double z = 0.007; z < kHeight; z += 0.002) {
      const double r = (lip && z > kHeight - 0.004) ? kRadius + 0.006 : kRadius;
      points.push_back((kAxis + Vector3(r * std::cos(a) + noise(rng), r * std::sin(a) + noise(rng), z)).cast<float>());
    }
  }
  if (with_handle) {
    const Vector3 d(std::cos(handle_angle), std::sin(handle_angle), 0);
    const Vector3 side(-d.y(), d.x(), 0);
    for (double r = kRadius + 0.008; r < kRadius + 0.025; r += 0.002) {
      for (double z = 0.02; z < 0.06; z += 0.003) {
        for (double w = -0.004; w <= 0.004; w += 0.002)
          points.push_back((kAxis + r * d + w * side + Vector3(0, 0, z)).cast<float>());
      }
    }
  }
  return points;
}

TEST(Handle, AHandleFacingTheCameraIsFoundWithItsAngle) {
  for (double angle : {0.0, 0.5, -0.6}) {
    const HandleResult h = detect_handle(mug(true, angle), {}, table(), kRadius, kEye, HandleParams{});
    ASSERT_TRUE(h.axis_found) << h.reason;
    EXPECT_TRUE(h.visible) << angle;
    EXPECT_LT((h.axis_point - kAxis).norm(), 0.003);
    EXPECT_NEAR(angle_about(h.direction, Vector3::UnitZ()), angle, 0.05);
    EXPECT_NEAR((h.position - kAxis).head<2>().norm(), kRadius + 0.016, 0.004);
  }
}

TEST(Handle, ABodyAloneHasNoVisibleHandle) {
  const HandleResult h = detect_handle(mug(false, 0), {}, table(), kRadius, kEye, HandleParams{});
  ASSERT_TRUE(h.axis_found) << h.reason;
  EXPECT_FALSE(h.visible);
  EXPECT_EQ(h.reason, "not visible");
}

TEST(Handle, TheRimLipIsNotAHandle) {
  const HandleResult h = detect_handle(mug(false, 0, true), {}, table(), kRadius, kEye, HandleParams{});
  EXPECT_FALSE(h.visible) << h.points << " lip points taken for a handle";
}

TEST(Handle, AHandleCutOffFromItsBodyCountsWhenNearby) {
  const Points all = mug(true, 1.0);
  const Points body = mug(false, 0);
  const Points handle(all.begin() + static_cast<long>(body.size()), all.end());
  const HandleResult h = detect_handle(body, handle, table(), kRadius, kEye, HandleParams{});
  EXPECT_TRUE(h.visible);
  EXPECT_EQ(h.nearby_points, h.points);
  EXPECT_NEAR(angle_about(h.direction, Vector3::UnitZ()), 1.0, 0.05);
}

TEST(Handle, AFlatFaceIsNoMugBody) {
  Points wall;  // a box side 10 cm wide facing the camera
  for (double y = -0.05; y <= 0.05; y += 0.002) {
    for (double z = 0.007; z < kHeight; z += 0.002) wall.push_back((kAxis + Vector3(0, y, z)).cast<float>());
  }
  const HandleResult h = detect_handle(wall, {}, table(), kRadius, kEye, HandleParams{});
  EXPECT_FALSE(h.axis_found) << h.body_points << " of " << wall.size() << " on a circle at " << h.axis_point.transpose()
                             << ", " << h.points << " handle points";
  EXPECT_FALSE(h.visible);
}

TEST(Handle, AnglesAreAboutTheAxisFromTheReference) {
  EXPECT_NEAR(angle_about(Vector3(0, 1, 0), Vector3::UnitZ()), M_PI / 2, 1e-12);
  EXPECT_NEAR(angle_about(Vector3(-1, 0, 0.3).normalized(), Vector3::UnitZ()), M_PI, 1e-12);
  EXPECT_NEAR(angle_about(Vector3(0, 0, 1), Vector3::UnitX(), Vector3::UnitY()), M_PI / 2, 1e-12);
}

}  // namespace
}  // namespace proxfusion::perception
