// The tag pose and the extrinsics against the simulator's ground truth: renders of the shipped
// cubes scene (robot_sim's camera, tag, noise), scored with the same functions as the
// synthesized cases.
#include <gtest/gtest.h>

#include <algorithm>
#include <opencv2/core.hpp>

#include "proxfusion/artag_extrinsics/testing/cases.h"
#include "proxfusion/robot_sim/simulation.h"

namespace proxfusion::artag_extrinsics {
namespace {

sim::World cubes_world() {
  sim::MeshCache meshes;
  return sim::build_world(sim::load_scene_file(std::string(PROXFUSION_SOURCE_DIR) + "/deploy/scenes/cubes.textproto"),
                          1, meshes);
}

void move(sim::Simulation& sim, const Vector3& p, double yaw) {
  static uint64_t id = 0;
  sim::ArmCommandInput command;
  command.id = ++id;
  command.X_BaseTool_target = robot::tool_pose_pointing_down(p, yaw);
  command.linear_speed = 0.2;
  sim.command_arm(command);
  for (int k = 0; k < 100000 && sim.in_motion(); ++k) sim.step(0.002);
}

PinholeCamera camera_of(const sim::World& world) {
  PinholeCamera camera;
  camera.fx = world.intrinsics.fx;
  camera.fy = world.intrinsics.fy;
  camera.cx = world.intrinsics.cx;
  camera.cy = world.intrinsics.cy;
  return camera;
}

cv::Mat render_color(sim::Simulation& sim, uint64_t seed) {
  std::vector<uint16_t> depth;
  std::vector<uint8_t> rgb;
  sim.render_frame(seed, &depth, &rgb);
  const auto& k = sim.world().intrinsics;
  return cv::Mat(k.height, k.width, CV_8UC3, rgb.data()).clone();
}

// Small wiggles of the wrist around the pose the coordinator shows the tag from.
Vector3 wiggle(int k) {
  return Vector3(0.55 + 0.01 * std::sin(k), 0.012 * std::cos(1.3 * k), 0.25 + 0.008 * std::sin(0.7 * k));
}

testing::ExtrinsicsCase sim_case(sim::World world, const std::string& name, int frames) {
  sim::Simulation sim(world, 0);
  testing::ExtrinsicsCase c;
  c.name = name;
  c.camera = camera_of(world);
  c.X_BaseCamera_true = world.X_BaseCamera;
  c.X_WristTag_true = world.tag.X_WristTag_true;
  c.X_WristTag_nominal = world.tag.X_WristTag_nominal;
  for (int k = 0; k < frames; ++k) {
    move(sim, wiggle(k), 0.05 * std::sin(0.9 * k));
    testing::ExtrinsicsFrame f;
    f.stamp = sim.now();
    f.color = render_color(sim, 100 + k);
    f.X_BaseWrist = sim.arm_state().X_BaseWrist;
    c.frames.push_back(f);
  }
  return c;
}

EstimatorSettings settings_for(const testing::ExtrinsicsCase& c) {
  EstimatorSettings s;
  s.X_WristTag = c.X_WristTag_nominal;
  s.tag_size = 0.06;
  return s;
}

TEST(SimRenderTruth, TagPoseErrorAgainstTheSimulatorsGroundTruth) {
  const sim::World world = cubes_world();
  sim::Simulation sim(world, 0);
  TagDetector detector{DetectorSettings()};
  std::vector<double> translation, angle;
  for (int k = 0; k < 12; ++k) {
    move(sim, wiggle(k), 0.1 * std::sin(0.9 * k));
    testing::TagPoseCase c;
    c.name = "sim_" + std::to_string(k);
    c.color = render_color(sim, 7 + k);
    c.camera = camera_of(world);
    c.X_CameraTag_true = world.X_BaseCamera.inverse() * sim.tag_pose();
    const testing::TagPoseError e = testing::evaluate_tag_pose(c, detector);
    ASSERT_TRUE(e.found) << c.name;
    translation.push_back(e.translation_m);
    angle.push_back(e.angle_rad);
  }
  std::sort(translation.begin(), translation.end());
  std::sort(angle.begin(), angle.end());
  const double t_median = translation[translation.size() / 2], a_median = angle[angle.size() / 2];
  std::cout << "simulator renders, tag ~0.75 m away: translation error median " << 1000 * t_median << " mm, max "
            << 1000 * translation.back() << " mm; angle error median " << a_median * 180 / M_PI << " deg, max "
            << angle.back() * 180 / M_PI << " deg\n";
  // One frame of a 49 px tag fixes its position well and its tilt poorly (a corner error of
  // 0.2 px tilts the pose by ~(0.2 / 49) * (0.75 m / 0.06 m) rad, about 3 degrees): the window
  // of frames is what makes the extrinsics good (next test).
  EXPECT_LT(t_median, 0.005);
  EXPECT_LT(a_median, 4.0 * M_PI / 180);
}

TEST(SimRenderTruth, ExtrinsicsErrorIsSmallWithTheNominalMountingAndAsDesignedWhenOff) {
  sim::World nominal = cubes_world();
  nominal.tag.X_WristTag_true = nominal.tag.X_WristTag_nominal;
  Diagnostics d1, d2;
  const testing::ExtrinsicsCase good = sim_case(nominal, "nominal", 20);
  const testing::ExtrinsicsOutcome a = testing::run_extrinsics_case(good, settings_for(good), d1);
  ASSERT_TRUE(a.estimate.has_value());
  const testing::ExtrinsicsCase off = sim_case(cubes_world(), "scene_error", 20);
  const testing::ExtrinsicsOutcome b = testing::run_extrinsics_case(off, settings_for(off), d2);
  ASSERT_TRUE(b.estimate.has_value());
  std::cout << "X_BaseCamera from simulator renders: nominal mounting " << 1000 * a.error_to_truth.translation
            << " mm / " << a.error_to_truth.rotation * 180 / M_PI << " deg; the scene's mounting error "
            << 1000 * b.error_to_truth.translation << " mm / " << b.error_to_truth.rotation * 180 / M_PI
            << " deg (the mounting error alone predicts "
            << 1000 * pose_difference(b.predicted, off.X_BaseCamera_true).translation << " mm; estimate to prediction "
            << 1000 * b.error_to_predicted.translation << " mm)\n";
  EXPECT_LT(a.error_to_truth.translation, 0.015);
  EXPECT_LT(a.error_to_truth.rotation, 1.0 * M_PI / 180);
  // The designed calibration error shows up (mostly a rotation in the cubes scene: a few degrees),
  // and it is what the mounting error predicts.
  EXPECT_GT(b.error_to_truth.rotation, 2.0 * M_PI / 180);
  EXPECT_GT(b.error_to_truth.rotation, 5.0 * a.error_to_truth.rotation);
  EXPECT_LT(b.error_to_predicted.translation, 0.015);
  EXPECT_LT(b.error_to_predicted.rotation, 1.0 * M_PI / 180);
}

}  // namespace
}  // namespace proxfusion::artag_extrinsics
