// Tag pose error against a known truth, on synthesized 640x480 images (tag36h11, 6 cm, Xtion-like
// pinhole fx = fy = 570.3, blur sigma 0.5 px, noise sigma 2 grey levels; detector: the service's
// defaults, quad_decimate 1.5, refine_edges on, unless a test says otherwise). The same evaluation runs on any
// TagPoseCase, so a simulator-render variant only supplies other cases (testing/cases.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "proxfusion/artag_extrinsics/testing/cases.h"

namespace proxfusion::artag_extrinsics {
namespace {

using testing::TagPoseCase;
using testing::TagPoseError;

struct Summary {
  size_t cases = 0, found = 0;
  double median_translation = 0, p95_translation = 0, median_angle_deg = 0, p95_angle_deg = 0, max_corner_px = 0;
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size() - 1) + 0.5))];
}

Summary score(const std::vector<TagPoseCase>& cases, const std::string& label, const DetectorSettings& settings = {}) {
  TagDetector detector(settings);
  Summary s;
  std::vector<double> t, a;
  for (const TagPoseCase& c : cases) {
    const TagPoseError e = testing::evaluate_tag_pose(c, detector);
    ++s.cases;
    if (!e.found) continue;
    ++s.found;
    t.push_back(e.translation_m);
    a.push_back(e.angle_rad * 180.0 / M_PI);
    s.max_corner_px = std::max(s.max_corner_px, e.max_corner_error_px);
  }
  s.median_translation = percentile(t, 0.5);
  s.p95_translation = percentile(t, 0.95);
  s.median_angle_deg = percentile(a, 0.5);
  s.p95_angle_deg = percentile(a, 0.95);
  std::printf(
      "%s: found %zu/%zu; translation error median %.1f mm, p95 %.1f mm; angle error median %.2f deg, p95 %.2f deg; "
      "worst corner %.2f px\n",
      label.c_str(), s.found, s.cases, 1000 * s.median_translation, 1000 * s.p95_translation, s.median_angle_deg,
      s.p95_angle_deg, s.max_corner_px);
  return s;
}

TEST(TagPoseAccuracy, AtOneMetreTheTranslationIsWithinMillimetresAndTheAngleWithinDegrees) {
  const Summary s = score(testing::synthetic_tag_pose_cases(1.0, 50.0 * M_PI / 180.0, 60, 11), "1.0 m, tilt <= 50 deg");
  EXPECT_EQ(s.found, s.cases);
  // Measured: median 1.0 mm, p95 2.7 mm; median 0.38 deg, p95 2.9 deg.
  EXPECT_LT(s.median_translation, 0.003);
  EXPECT_LT(s.p95_translation, 0.008);
  EXPECT_LT(s.median_angle_deg, 1.0);
  EXPECT_LT(s.p95_angle_deg, 5.0);
  EXPECT_LT(s.max_corner_px, 0.5);
}

// The shipped quad_decimate (1.5) against full resolution and 2; and how far each reaches.
TEST(TagPoseAccuracy, DecimatedQuadDetectionWithRefinedEdgesKeepsTheAccuracy) {
  const auto cases = testing::synthetic_tag_pose_cases(1.0, 50.0 * M_PI / 180.0, 60, 11);
  for (double decimate : {1.0, 2.0}) {
    DetectorSettings settings;
    settings.quad_decimate = decimate;
    const Summary s = score(cases, "1.0 m, quad_decimate " + std::to_string(decimate).substr(0, 3), settings);
    EXPECT_EQ(s.found, s.cases);
    EXPECT_LT(s.median_translation, 0.003);
    EXPECT_LT(s.median_angle_deg, 1.0);
  }
  for (double decimate : {1.0, 1.5, 2.0}) {
    DetectorSettings settings;
    settings.quad_decimate = decimate;
    score(testing::synthetic_tag_pose_cases(1.5, 50.0 * M_PI / 180.0, 40, 14),
          "1.5 m, quad_decimate " + std::to_string(decimate).substr(0, 3), settings);
  }
}

TEST(TagPoseAccuracy, CloserIsMorePrecise) {
  const Summary near =
      score(testing::synthetic_tag_pose_cases(0.5, 50.0 * M_PI / 180.0, 40, 12), "0.5 m, tilt <= 50 deg");
  const Summary far =
      score(testing::synthetic_tag_pose_cases(1.5, 50.0 * M_PI / 180.0, 40, 13), "1.5 m, tilt <= 50 deg");
  EXPECT_EQ(near.found, near.cases);
  EXPECT_LT(near.median_translation, far.median_translation);
  EXPECT_LT(near.median_angle_deg, 1.5);
}

}  // namespace
}  // namespace proxfusion::artag_extrinsics
