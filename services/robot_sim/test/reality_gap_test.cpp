// The reality gap's error sources: each one's statistics match its configuration, and each is
// off unless the scene turns it on.
#include "proxfusion/robot_sim/reality_gap.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "proxfusion/robot_sim/simulation.h"
#include "sim_test_helpers.h"

namespace proxfusion::sim {
namespace {

struct Stats {
  double mean = 0, sd = 0;
};
Stats stats(const std::vector<double>& values) {
  Stats s;
  for (double v : values) s.mean += v;
  s.mean /= static_cast<double>(values.size());
  for (double v : values) s.sd += (v - s.mean) * (v - s.mean);
  s.sd = std::sqrt(s.sd / static_cast<double>(values.size() - 1));
  return s;
}

// The draws' standard deviation is the configured sigma within 5 % (a few sd of the estimate at
// the thousands of draws the tests make; a wrong factor or a missing term fails it).
#define EXPECT_SPREAD(values, sigma) EXPECT_NEAR(stats(values).sd, (sigma), 0.05 * (sigma)) << #values

// Only the one part under test on: every other magnitude zero.
pb::CameraErrors camera_only() {
  pb::CameraErrors c;
  c.set_focal_sigma(0);
  c.set_aspect_sigma(0);
  c.set_principal_point_sigma_px(0);
  c.set_k1(0);
  c.set_k2(0);
  c.set_k3(0);
  c.set_registration_sigma_px(0);
  c.set_depth_quadratic_sigma(0);
  c.set_pattern_sigma_1m(0);
  c.set_flying_pixel_fraction(0);
  return c;
}

// A synthetic pinhole render: depth `z` everywhere, colour a gradient, one id.
RenderOutput flat_render(const Intrinsics& k, float z) {
  RenderOutput r;
  r.width = k.width;
  r.height = k.height;
  const size_t n = static_cast<size_t>(k.width) * k.height;
  r.depth.assign(n, z);
  r.id.assign(n, 1);
  r.cos_view.assign(n, 1.0f);
  r.rgb.assign(3 * n, 0);
  return r;
}

TEST(CameraTruth, WithoutItsBlockTheTrueCameraIsThePublishedOne) {
  const Intrinsics published;
  const CameraTruth truth = CameraTruth::draw(nullptr, published, 0.02, 7);
  EXPECT_FALSE(truth.enabled);
  EXPECT_EQ(truth.true_pinhole.fx, published.fx);
  EXPECT_EQ(truth.true_pinhole.cy, published.cy);
  pb::CameraErrors off;
  off.set_enabled(false);
  EXPECT_FALSE(CameraTruth::draw(&off, published, 0.02, 7).enabled);
}

TEST(CameraTruth, DrawnIntrinsicsRegistrationAndDepthErrorsHaveTheConfiguredSpread) {
  const pb::CameraErrors config;  // the published defaults
  const Intrinsics published;
  std::vector<double> focal, aspect, cx, cy, du, q;
  for (uint32_t seed = 1; seed <= 4000; ++seed) {
    const CameraTruth t = CameraTruth::draw(&config, published, 0.02, seed);
    focal.push_back(t.true_pinhole.fx / published.fx - 1.0);
    aspect.push_back(t.true_pinhole.fy / t.true_pinhole.fx - 1.0);
    cx.push_back(t.true_pinhole.cx - published.cx);
    cy.push_back(t.true_pinhole.cy - published.cy);
    du.push_back(t.registration_du);
    q.push_back(t.depth_quadratic);
  }
  // 4000 draws: the sd of a sd estimate is ~1.1 %; 5 % is a loose bound that still fails on a
  // wrong factor or a missing term.
  EXPECT_SPREAD(focal, config.focal_sigma());
  EXPECT_SPREAD(aspect, config.aspect_sigma());
  EXPECT_SPREAD(cx, config.principal_point_sigma_px());
  EXPECT_SPREAD(cy, config.principal_point_sigma_px());
  EXPECT_SPREAD(du, config.registration_sigma_px());
  EXPECT_SPREAD(q, config.depth_quadratic_sigma());
  EXPECT_NEAR(stats(focal).mean, 0.0, 4 * config.focal_sigma() / std::sqrt(4000.0));
}

TEST(CameraTruth, UndistortInvertsTheLensModel) {
  pb::CameraErrors config = camera_only();
  config.set_k1(0.2312);
  config.set_k2(-0.7849);
  config.set_k3(0.9172);
  const CameraTruth t = CameraTruth::draw(&config, Intrinsics(), 0.02, 1);
  for (const auto& [u, v] : std::vector<std::pair<double, double>>{{10, 10}, {600, 50}, {320, 240}, {100, 400}}) {
    const Eigen::Vector2d ray = t.undistort_pixel(u, v);
    const Eigen::Vector2d back = t.project_normalised(ray.x(), ray.y());
    EXPECT_NEAR(back.x(), u, 1e-6);
    EXPECT_NEAR(back.y(), v, 1e-6);
  }
  // The size the comment states: 1.6 % at r = 0.3.
  EXPECT_NEAR(t.radial_factor(0.09) - 1.0, 0.016, 0.001);
}

TEST(CameraTruth, TheLensMovesAnImagedPointWhereTheModelSays) {
  pb::CameraErrors config = camera_only();
  config.set_k1(0.2312);
  config.set_k2(-0.7849);
  config.set_k3(0.9172);
  const Intrinsics k;
  const CameraTruth t = CameraTruth::draw(&config, k, 0.02, 1);
  // A bright 5x5 square in the pinhole render, 200 px right and 150 px down of the centre.
  RenderOutput pinhole = flat_render(k, 1.0f);
  const int u0 = 520, v0 = 390;
  for (int v = v0 - 2; v <= v0 + 2; ++v) {
    for (int u = u0 - 2; u <= u0 + 2; ++u) pinhole.rgb[3 * (v * k.width + u)] = 255;
  }
  RenderOutput out;
  t.apply(pinhole, 1, &out);
  double su = 0, sv = 0, weight = 0;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const double w = out.rgb[3 * (v * k.width + u)];
      su += w * u;
      sv += w * v;
      weight += w;
    }
  }
  const Eigen::Vector2d expected = t.project_normalised((u0 - k.cx) / k.fx, (v0 - k.cy) / k.fy);
  ASSERT_GT(weight, 0);
  EXPECT_NEAR(su / weight, expected.x(), 0.3);
  EXPECT_NEAR(sv / weight, expected.y(), 0.3);
  EXPECT_GT(expected.x() - u0, 4.0) << "the default lens should move this point by several pixels";
}

TEST(CameraTruth, DepthIsMisregisteredAgainstColourByTheDrawnShift) {
  pb::CameraErrors config = camera_only();
  config.set_registration_sigma_px(3.0);
  const Intrinsics k;
  const CameraTruth t = CameraTruth::draw(&config, k, 0.02, 5);
  ASSERT_GT(std::abs(t.registration_du), 0.5);
  // A vertical edge at u = 320 in both colour and depth of the pinhole render.
  RenderOutput pinhole = flat_render(k, 2.0f);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 320; u < k.width; ++u) {
      pinhole.depth[v * k.width + u] = 1.0f;
      pinhole.rgb[3 * (v * k.width + u)] = 255;
    }
  }
  RenderOutput out;
  t.apply(pinhole, 1, &out);
  const int row = 240;
  int depth_edge = -1, colour_edge = -1;
  for (int u = 1; u < k.width && (depth_edge < 0 || colour_edge < 0); ++u) {
    if (depth_edge < 0 && out.depth[row * k.width + u] < 1.5f) depth_edge = u;
    if (colour_edge < 0 && out.rgb[3 * (row * k.width + u)] >= 128) colour_edge = u;
  }
  // The depth pixel u shows the colour at u + du: its edge is du to the left.
  EXPECT_NEAR(colour_edge - depth_edge, t.registration_du, 1.0);
}

TEST(CameraTruth, SystematicDepthErrorGrowsWithTheSquareOfRange) {
  pb::CameraErrors config = camera_only();
  config.set_depth_quadratic_sigma(0.003);
  const Intrinsics k;
  const CameraTruth t = CameraTruth::draw(&config, k, 0.02, 3);
  ASSERT_NE(t.depth_quadratic, 0.0);
  for (const float z : {1.0f, 2.0f}) {
    RenderOutput out;
    t.apply(flat_render(k, z), 1, &out);
    const double measured = out.depth[240 * k.width + 320];
    EXPECT_NEAR(measured - z, t.depth_quadratic * z * z, 1e-5);
  }
}

TEST(CameraTruth, TheFixedPatternIsStaticHasTheConfiguredSigmaAndDoesNotAverageOut) {
  pb::CameraErrors config = camera_only();
  config.set_pattern_sigma_1m(0.0015);
  const Intrinsics k;
  const CameraTruth t = CameraTruth::draw(&config, k, 0.02, 11);
  RenderOutput first, second;
  t.apply(flat_render(k, 1.5f), 1, &first);
  t.apply(flat_render(k, 1.5f), 2, &second);
  EXPECT_EQ(first.depth, second.depth) << "the pattern must not change from frame to frame";
  std::vector<double> error;
  for (size_t p = 0; p < first.depth.size(); p += 7) error.push_back(first.depth[p] - 1.5);
  const double expected = 0.0015 * 1.5 * 1.5;
  // ~2500 independent cells over the image: 10 % covers the sampling spread.
  EXPECT_NEAR(stats(error).sd, expected, 0.1 * expected);
  // Through the per-frame noise too: 30 frames averaged keep the pattern.
  pb::DepthNoise noise;
  DepthNoiseModel model(noise, k);
  std::vector<double> sum(first.depth.size(), 0.0);
  std::vector<int> count(first.depth.size(), 0);
  for (uint64_t frame = 0; frame < 30; ++frame) {
    RenderOutput biased;
    RenderOutput flat = flat_render(k, 1.5f);
    t.apply(flat, frame, &biased);
    std::vector<uint16_t> mm;
    std::vector<uint8_t> rgb;
    model.apply(biased, frame + 100, &mm, &rgb);
    for (size_t p = 0; p < mm.size(); ++p) {
      if (mm[p] == 0) continue;
      sum[p] += mm[p] * 1e-3;
      ++count[p];
    }
  }
  std::vector<double> averaged, pattern;
  for (size_t p = 0; p < sum.size(); p += 97) {
    if (count[p] < 20) continue;
    averaged.push_back(sum[p] / count[p] - 1.5);
    pattern.push_back(first.depth[p] - 1.5);
  }
  // The 30-frame average follows the pattern: their difference is far smaller than the pattern.
  std::vector<double> residual(averaged.size());
  for (size_t i = 0; i < averaged.size(); ++i) residual[i] = averaged[i] - pattern[i];
  EXPECT_LT(stats(residual).sd, 0.5 * stats(pattern).sd);
}

TEST(CameraTruth, FlyingPixelsAppearAtDepthEdgesAtTheConfiguredRate) {
  pb::CameraErrors config = camera_only();
  config.set_flying_pixel_fraction(0.3);
  const Intrinsics k;
  const CameraTruth t = CameraTruth::draw(&config, k, 0.02, 2);
  RenderOutput pinhole = flat_render(k, 2.0f);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 320; u < k.width; ++u) pinhole.depth[v * k.width + u] = 1.0f;
  }
  int edge_pixels = 0, flying = 0, elsewhere = 0;
  for (uint64_t frame = 0; frame < 20; ++frame) {
    RenderOutput out;
    t.apply(pinhole, frame, &out);
    for (int v = 1; v + 1 < k.height; ++v) {
      for (int u = 1; u + 1 < k.width; ++u) {
        const float d = out.depth[v * k.width + u];
        const bool between = d > 1.0001f && d < 1.9999f;
        if (u == 319 || u == 320) {
          ++edge_pixels;
          flying += between;
        } else {
          elsewhere += between;
        }
      }
    }
  }
  EXPECT_NEAR(static_cast<double>(flying) / edge_pixels, 0.3, 0.03);
  EXPECT_EQ(elsewhere, 0);
}

TEST(ArmTruth, ReportedAndTruePosesAreInverses) {
  const pb::ArmErrors config;
  const ArmTruth t = ArmTruth::draw(&config, 3);
  const Isometry3 reported = robot::tool_pose_pointing_down(Vector3(0.5, -0.1, 0.05), 0.3);
  const Isometry3 truth = t.true_pose(reported);
  EXPECT_GT((truth.translation() - reported.translation()).norm(), 1e-4);
  const Isometry3 back = t.reported_pose(truth);
  EXPECT_LT((back.translation() - reported.translation()).norm(), 1e-12);
  EXPECT_TRUE(back.linear().isApprox(reported.linear(), 1e-12));
  EXPECT_NEAR(t.true_width(t.reported_width(0.05)), 0.05, 1e-12);
  // A point in the arm's frame is where the reported tool centre sits when the true one is on it,
  // whatever the tool's rotation.
  const Isometry3 turned = robot::tool_pose_pointing_down(reported.translation(), 1.4);
  EXPECT_LT((t.reported_position(t.true_pose(turned).translation()) - reported.translation()).norm(), 1e-12);
  EXPECT_LT((t.reported_position(truth.translation()) - back.translation()).norm(), 1e-15);
  EXPECT_EQ(ArmTruth().reported_position(Vector3(0.1, 0.2, 0.3)), Vector3(0.1, 0.2, 0.3)) << "no arm errors";
  // The fingertips 10 cm below the tool: where the arm says they are when they truly are at a
  // point is where the reported pose puts them.
  const Vector3 tip_in_tool(0, 0, 0.1);  // +z_tool points down for this pose
  const Vector3 true_tip = truth * tip_in_tool;
  const Vector3 lever = reported.linear() * tip_in_tool;
  EXPECT_LT((t.reported_point(true_tip, lever) - reported * tip_in_tool).norm(), 1e-12);
  EXPECT_GT((t.reported_point(true_tip, lever) - t.reported_position(true_tip)).norm(), 1e-5) << "the lever turns";
}

TEST(ArmTruth, DrawnErrorsHaveTheConfiguredSpread) {
  const pb::ArmErrors config;
  std::vector<double> offset, gradient, angle, width_offset, width_scale;
  for (uint32_t seed = 1; seed <= 3000; ++seed) {
    const ArmTruth t = ArmTruth::draw(&config, seed);
    for (int i = 0; i < 3; ++i) offset.push_back(t.offset[i]);
    gradient.push_back(t.gradient(1, 2));
    angle.push_back(Eigen::AngleAxisd(t.rotation).angle());
    width_offset.push_back(t.width_offset);
    width_scale.push_back(t.width_scale);
  }
  EXPECT_SPREAD(offset, config.offset_sigma());
  EXPECT_SPREAD(gradient, config.gradient_sigma());
  EXPECT_SPREAD(width_offset, config.width_offset_sigma());
  EXPECT_SPREAD(width_scale, config.width_scale_sigma());
  // The angle of a 3-D normal small rotation: Maxwell, mean sigma * sqrt(8 / pi).
  const double sigma = config.rotation_sigma_deg() * M_PI / 180.0;
  EXPECT_NEAR(stats(angle).mean, sigma * std::sqrt(8.0 / M_PI), 0.05 * sigma);
}

TEST(ArmTruth, TheSimulatedArmReportsWhereItWasToldWhileTheToolIsElsewhere) {
  World world = testing::load_world("cubes", 4);
  pb::ArmErrors config;
  world.arm_truth = ArmTruth::draw(&config, 4);
  Simulation sim(world, 0);
  const Isometry3 target = robot::tool_pose_pointing_down(Vector3(0.45, 0.1, 0.2), 0.0);
  testing::move_tool(sim, target.translation(), 0.0);
  EXPECT_LT((sim.arm_state().X_BaseTool.translation() - target.translation()).norm(), 1e-6);
  const Vector3 expected = world.arm_truth.true_pose(target).translation();
  EXPECT_LT((sim.true_tool_pose().translation() - expected).norm(), 1e-6);
  EXPECT_GT((sim.true_tool_pose().translation() - target.translation()).norm(), 5e-4);
  testing::set_width(sim, 0.06);
  EXPECT_NEAR(sim.gripper_state().width, 0.06, 1e-6);
  EXPECT_NEAR(sim.true_width(), world.arm_truth.true_width(0.06), 1e-6);
}

TEST(FingerTruth, BaseValuesDriftAtTheDrawnRate) {
  World world = testing::load_world("cubes", 2);
  pb::FingerErrors config;
  config.set_cross_talk(0);
  config.set_incidence_exponent(1);
  world.finger_truth = FingerTruth::draw(&config, robot::kSensorCount, 2);
  Simulation sim(world, 0);
  // At home the inner sensors see nothing but the other finger's pad, which does not move.
  const auto mean_counts = [&sim]() {
    std::array<double, robot::kSensorCount> mean{};
    for (int k = 0; k < 400; ++k) {
      const auto counts = sim.sample_fingers();
      for (int i = 0; i < robot::kSensorCount; ++i) mean[i] += counts[i] / 400.0;
    }
    return mean;
  };
  const auto before = mean_counts();
  sim.advance_idle(from_seconds(600.0));
  const auto after = mean_counts();
  for (int i = 0; i < robot::kSensorCount; ++i) {
    const double expected = world.finger_truth.drift_per_s[i] * 600.0;
    // The count's noise (8 counts) over 400 samples: 0.4 counts; 2 counts is a loose bound.
    EXPECT_NEAR(after[i] - before[i], expected, 2.0) << "sensor " << i;
  }
  std::vector<double> drift;
  for (uint32_t seed = 1; seed <= 300; ++seed) {
    const FingerTruth t = FingerTruth::draw(&config, robot::kSensorCount, seed);
    for (double d : t.drift_per_s) drift.push_back(d * 60.0);
  }
  EXPECT_SPREAD(drift, config.drift_sigma_per_min());
}

TEST(FingerTruth, NeighboursLeakTheConfiguredFractionOfTheirSignal) {
  World plain = testing::load_world("cubes", 1);
  World leaky = plain;
  pb::FingerErrors config;
  config.set_drift_sigma_per_min(0);
  config.set_incidence_exponent(1);
  config.set_cross_talk(0.1);
  leaky.finger_truth = FingerTruth::draw(&config, robot::kSensorCount, 1);
  Simulation a(plain, 0), b(leaky, 0);
  // In the air, nearly closed: each inner sensor sees the other pad 2 cm away, a few hundred counts.
  testing::set_width(a, 0.02, false);
  testing::set_width(b, 0.02, false);
  std::array<double, robot::kSensorCount> mean_a{}, mean_b{};
  for (int k = 0; k < 400; ++k) {
    const auto ca = a.sample_fingers(), cb = b.sample_fingers();
    for (int i = 0; i < robot::kSensorCount; ++i) {
      mean_a[i] += ca[i] / 400.0;
      mean_b[i] += cb[i] / 400.0;
    }
  }
  const auto signal = [&](int i) { return mean_a[i] - a.sensors().parameters(i).c; };
  for (int i : {3, 11}) {  // middle sensors: two neighbours each
    const double expected = mean_a[i] + 0.1 * (signal(i - 1) + signal(i + 1));
    EXPECT_NEAR(mean_b[i], expected, 2.0 + 0.02 * std::abs(expected - mean_a[i])) << "sensor " << i;
  }
  ASSERT_GT(signal(3), 50.0) << "the test needs a signal to leak";
}

TEST(RandomLayout, SizeToleranceSpreadsTheCopiesUniformly) {
  const SceneFile file = load_scene_file(testing::scene_path("cubes_real"));
  ASSERT_GT(file.scene->random_layout(0).size_tolerance(), 0.0);
  const double tolerance = file.scene->random_layout(0).size_tolerance();
  const double nominal = file.scene->random_layout(0).template_object().box().size_x();
  MeshCache meshes;
  std::vector<double> deviation;
  for (uint32_t seed = 1; seed <= 60; ++seed) {
    const World world = build_world(file, seed, meshes);
    for (const auto& o : world.objects) {
      const double size = 2.0 * o.contact.front().half_extents.x();
      EXPECT_LE(std::abs(size - nominal), tolerance + 1e-12);
      deviation.push_back(size - nominal);
    }
  }
  // Uniform in +-t: sd t / sqrt(3).
  EXPECT_NEAR(stats(deviation).sd, tolerance / std::sqrt(3.0), 0.1 * tolerance / std::sqrt(3.0));
}

}  // namespace
}  // namespace proxfusion::sim
