#include "proxfusion/robot_sim/depth_noise.h"

#include <gtest/gtest.h>

#include <cmath>

namespace proxfusion::sim {
namespace {

// A camera at the origin (optical frame = base) looking at a wall.
struct WallScene {
  Intrinsics intrinsics;
  TriangleMesh wall;
  RenderOutput ideal;
  explicit WallScene(double distance, double tilt_deg = 0.0) {
    wall = mesh::make_box_at(Vector3(6, 6, 0.01), Vector3(0, 0, 0.005));
    RenderItem item;
    item.mesh = &wall;
    item.X_BaseItem = make_pose_rpy(Vector3(0, 0, distance), tilt_deg * M_PI / 180.0, 0, 0);
    item.id = 1;
    Renderer renderer(intrinsics);
    renderer.render({item}, Isometry3::Identity(), Vector3(0, 0, -1), &ideal);
  }
};

TEST(DepthNoise, MeasuredAxialSigmaAtOneMetreMatchesTheFormulaWithin20Percent) {
  WallScene scene(1.0);
  pb::DepthNoise config;
  DepthNoiseModel model(config, scene.intrinsics);
  std::vector<uint16_t> depth;
  std::vector<uint8_t> rgb;
  model.apply(scene.ideal, 42, &depth, &rgb);
  double sum = 0, sum_sq = 0;
  int n = 0;
  for (int v = 140; v < 340; ++v) {
    for (int u = 220; u < 420; ++u) {
      const uint16_t d = depth[v * 640 + u];
      if (d == 0) continue;
      sum += d * 1e-3;
      sum_sq += d * 1e-3 * d * 1e-3;
      ++n;
    }
  }
  ASSERT_GT(n, 30000);
  const double mean = sum / n, sigma = std::sqrt(sum_sq / n - mean * mean);
  const double expected = 0.0012 + 0.0019 * (1.0 - 0.4) * (1.0 - 0.4);
  EXPECT_NEAR(mean, 1.0, 0.002);
  EXPECT_NEAR(sigma, expected, 0.2 * expected) << "measured " << sigma << " m, formula " << expected << " m";
}

TEST(DepthNoise, StepsOfTheQuantisationGrowWithTheSquareOfDepth) {
  WallScene scene(1.0);
  DepthNoiseModel model(pb::DepthNoise(), scene.intrinsics);
  EXPECT_NEAR(model.quantisation_step(2.0) / model.quantisation_step(1.0), 4.0, 1e-9);
  EXPECT_NEAR(model.quantisation_step(1.0), 1.0 / (0.075 * 570.3 * 8), 1e-12);
}

TEST(DepthNoise, GrazingSurfacesDropOut) {
  WallScene facing(1.0), grazing(1.0, 84.0);
  DepthNoiseModel model(pb::DepthNoise(), facing.intrinsics);
  std::vector<uint16_t> depth;
  std::vector<uint8_t> rgb;
  auto valid_fraction = [&](const RenderOutput& ideal) {
    model.apply(ideal, 7, &depth, &rgb);
    int rendered = 0, valid = 0;
    for (size_t i = 0; i < depth.size(); ++i) {
      if (ideal.depth[i] > 0.5f && ideal.depth[i] < 3.0f) {
        ++rendered;
        valid += depth[i] > 0;
      }
    }
    return rendered ? static_cast<double>(valid) / rendered : 0.0;
  };
  EXPECT_GT(valid_fraction(facing.ideal), 0.99);
  EXPECT_LT(valid_fraction(grazing.ideal), 0.4);
}

TEST(DepthNoise, OutOfRangeIsNoReturnAndTheSameSeedGivesTheSameFrame) {
  WallScene near(0.3);
  DepthNoiseModel model(pb::DepthNoise(), near.intrinsics);
  std::vector<uint16_t> a, b;
  std::vector<uint8_t> rgb;
  model.apply(near.ideal, 1, &a, &rgb);
  EXPECT_EQ(a[240 * 640 + 320], 0);  // closer than the 0.4 m minimum range
  WallScene scene(1.2);
  model.apply(scene.ideal, 5, &a, &rgb);
  model.apply(scene.ideal, 5, &b, &rgb);
  EXPECT_EQ(a, b);
  model.apply(scene.ideal, 6, &b, &rgb);
  EXPECT_NE(a, b);
}

}  // namespace
}  // namespace proxfusion::sim
