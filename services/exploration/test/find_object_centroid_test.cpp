#include "proxfusion/exploration/find_object_centroid.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <random>

#include "exploration.pb.h"
#include "sim_hand.h"

namespace proxfusion::exploration {
namespace {

sim::World cubes_world(uint32_t seed) {
  sim::MeshCache meshes;
  return sim::build_world(sim::load_scene_file(std::string(PROXFUSION_SOURCE_DIR) + "/deploy/scenes/cubes.textproto"),
                          seed, meshes);
}

CentroidParameters parameters(const sim::World& world) {
  CentroidParameters p;
  p.gripper = world.robot.gripper;
  return p;
}

// Vision estimates off by up to the search radius in any direction: the fingers find the true
// centre to within a couple of millimetres, and no cube moves.
TEST(FindObjectCentroid, FindsEveryCubeFromAnEstimateOffByUpToTheSearchRadius) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), radius(0.0, 0.03), dz(-0.01, 0.01);
  for (uint32_t seed : {1u, 2u}) {
    sim::Simulation sim(cubes_world(seed), 0);
    testing::SimHand hand(sim);
    for (size_t i = 0; i < sim.world().objects.size(); ++i) {
      const Vector3 truth = sim.world().objects[i].centroid_in_base();
      const double a = angle(rng), r = radius(rng);
      const Vector3 estimate = truth + Vector3(r * std::cos(a), r * std::sin(a), dz(rng));
      const CentroidResult result = find_object_centroid(hand, estimate, 0.025, parameters(sim.world()));
      ASSERT_TRUE(result.found) << "seed " << seed << " cube " << i << ": " << result.message;
      const Vector3 error = result.centroid - truth;
      EXPECT_LT(error.head<2>().norm(), 0.002) << "seed " << seed << " cube " << i << " error " << error.transpose();
      EXPECT_LT(std::abs(error.z()), 0.003) << "seed " << seed << " cube " << i;
      EXPECT_FALSE(sim.disturbed(i)) << "seed " << seed << " cube " << i << " moved "
                                     << sim.world().objects[i].displacement();
      EXPECT_EQ(sim.collisions(), 0u);
      EXPECT_EQ(result.contact_points.size(), 4u);
    }
  }
}

// A goal cut short leaves the fingers down beside a cube (an exploration that crashed mid-search).
// The next goal, for any other cube, lifts straight up before it moves over: nothing is swept.
TEST(FindObjectCentroid, StartsWithTheFingersDownBesideACubeWithoutSweepingIt) {
  const size_t cube_count = cubes_world(1).objects.size();
  for (size_t other = 1; other < cube_count; ++other) {
    sim::Simulation sim(cubes_world(1), 0);
    testing::SimHand hand(sim);
    const CentroidParameters p = parameters(sim.world());
    // Fingertips 8 mm above the table, cube 0 between the pads, 3 mm from each.
    const Vector3 first = sim.world().objects[0].centroid_in_base();
    const Vector3 low(first.x(), first.y(), 0.008 + p.gripper.finger_length);
    ASSERT_EQ(hand.move_to(robot::tool_pose_pointing_down(low + Vector3(0, 0, 0.1), p.yaw), 0.1),
              MotionOutcome::kReached);
    ASSERT_EQ(hand.set_gripper(0.025 + 2 * 0.003, false, 0.05), MotionOutcome::kReached);  // pads 3 mm off
    ASSERT_EQ(hand.move_to(robot::tool_pose_pointing_down(low, p.yaw), 0.02), MotionOutcome::kReached);
    ASSERT_FALSE(sim.disturbed(0));

    const Vector3 truth = sim.world().objects[other].centroid_in_base();
    const CentroidResult result = find_object_centroid(hand, truth, 0.025, p);
    ASSERT_TRUE(result.found) << "cube " << other << ": " << result.message;
    EXPECT_LT((result.centroid - truth).head<2>().norm(), 0.002) << "cube " << other;
    for (size_t i = 0; i < sim.world().objects.size(); ++i) {
      EXPECT_FALSE(sim.disturbed(i)) << "going for cube " << other << ", cube " << i << " moved "
                                     << sim.world().objects[i].displacement();
    }
    EXPECT_EQ(sim.collisions(), 0u) << "going for cube " << other;
  }
}

// Cubes that are not what the behaviour is told (issue 14): it is always told 2.5 cm and yaw 0.
// Another edge length moves where the pads touch, not the centre they bracket (the opposite
// contacts of a squeeze are symmetric about it). A yaw puts the first contacts on an edge near a
// corner instead of a face, which the behaviour does not model; the centre must still hold to
// the 2 mm of the nominal cubes, and nothing may be pushed.
TEST(FindObjectCentroid, ACubeOfAnotherSizeOrYawThanItWasToldIsCentredWithoutBeingPushed) {
  // Measured on seed 1 (4 cubes each, 2026-12-18), worst centre error in the table plane:
  // 2.2 cm at +-10 deg 0.16 mm, 2.8 cm at +-10 deg 0.49 mm (before the centre came from the
  // grasp: 0.55 and 0.40 mm; each alone, 7 cubes: 2.2 cm 0.38, 2.8 cm 0.28, +-5 deg 0.27,
  // +-10 deg 0.54 mm).
  for (const double edge : {0.022, 0.028}) {
    const double yaw = 0.175;  // rad: each cube's yaw within +-10 deg
    sim::MeshCache meshes;
    sim::SceneFile file = sim::load_scene_file(std::string(PROXFUSION_SOURCE_DIR) + "/deploy/scenes/cubes.textproto");
    auto* layout = file.scene->mutable_random_layout(0);
    auto* box = layout->mutable_template_object()->mutable_box();
    box->set_size_x(edge);
    box->set_size_y(edge);
    box->set_size_z(edge);
    layout->set_yaw_min(-yaw);
    layout->set_yaw_max(yaw);
    sim::Simulation sim(sim::build_world(file, 1, meshes), 0);
    testing::SimHand hand(sim);
    double worst = 0;
    for (size_t i = 0; i < 4; ++i) {
      const Vector3 truth = sim.world().objects[i].centroid_in_base();
      const Vector3 estimate = truth + Vector3(0.012, -0.008, 0.004);  // vision, off by 1.5 cm
      const CentroidResult result = find_object_centroid(hand, estimate, 0.025, parameters(sim.world()));
      ASSERT_TRUE(result.found) << "edge " << edge << " cube " << i << ": " << result.message;
      const double error = (result.centroid - truth).head<2>().norm();
      worst = std::max(worst, error);
      EXPECT_LT(error, 0.002) << "edge " << edge << " cube " << i;
      EXPECT_LT(std::abs(result.centroid.z() - truth.z()), 0.003) << "edge " << edge << " cube " << i;
      EXPECT_FALSE(sim.disturbed(i)) << "edge " << edge << " cube " << i << " moved "
                                     << sim.world().objects[i].displacement();
    }
    EXPECT_EQ(sim.collisions(), 0u);
    std::printf("edge %.1f cm, yaw within +-10 deg: worst centre error %.2f mm\n", 100 * edge, 1000 * worst);
  }
}

TEST(FindObjectCentroid, ReportsNotFoundWhenNothingIsThere) {
  sim::Simulation sim(cubes_world(1), 0);
  testing::SimHand hand(sim);
  // A spot on the table far from every cube.
  CentroidParameters p = parameters(sim.world());
  p.max_attempts = 1;
  const CentroidResult result = find_object_centroid(hand, Vector3(0.9, 0.45, 0.0125), 0.025, p);
  EXPECT_FALSE(result.found);
  EXPECT_NE(result.message.find("never saw"), std::string::npos) << result.message;
  EXPECT_EQ(sim.collisions(), 0u);
}

}  // namespace
}  // namespace proxfusion::exploration

namespace proxfusion::exploration {
namespace {

TEST(FindObjectCentroidBehaviour, TheStructsDefaultsAreTheSchemas) {
  const CentroidParameters schema = centroid_parameters(pb::ExplorationConfig());
  const CentroidParameters code;
  EXPECT_EQ(schema.open_width, code.open_width);
  EXPECT_EQ(schema.search_radius, code.search_radius);
  EXPECT_EQ(schema.eps_table, code.eps_table);
  EXPECT_EQ(schema.eps_cube, code.eps_cube);
  EXPECT_EQ(schema.approach_height, code.approach_height);
  EXPECT_EQ(schema.fast_speed, code.fast_speed);
  EXPECT_EQ(schema.slow_speed, code.slow_speed);
  EXPECT_EQ(schema.coarse_step, code.coarse_step);
  EXPECT_EQ(schema.fine_step, code.fine_step);
  EXPECT_EQ(schema.edge_gap, code.edge_gap);
  EXPECT_EQ(schema.edge_step, code.edge_step);
  EXPECT_EQ(schema.centre_tolerance, code.centre_tolerance);
  EXPECT_EQ(schema.max_attempts, code.max_attempts);
  EXPECT_EQ(schema.sweep_margin, code.sweep_margin);
  EXPECT_EQ(schema.max_steps, code.max_steps);
}

TEST(BehaviourRegistry, FindsBehavioursByIdAndRejectsUnknownOnesAndBadRequests) {
  BehaviourRegistry registry;
  registry.add(std::make_unique<FindObjectCentroidBehaviour>(CentroidParameters{}));
  EXPECT_THROW(registry.add(std::make_unique<FindObjectCentroidBehaviour>(CentroidParameters{})), std::logic_error);
  BehaviourRequest request;
  request.behaviour = "find_object_centroid";
  request.object_size = 0.025;
  EXPECT_EQ(check_request(registry, request), "");
  request.object_size = 0.5;
  EXPECT_EQ(check_request(registry, request), "object size must be in (0, 0.2) m");
  request.object_size = 0.025;
  request.parameters["yaw"] = std::nan("");
  EXPECT_EQ(check_request(registry, request), "parameter 'yaw' is not finite");
  request.behaviour = "juggle";
  EXPECT_EQ(check_request(registry, request), "unknown behaviour 'juggle' (known: find_object_centroid)");
}

TEST(FindObjectCentroidBehaviour, RunsThroughTheRegistryAndNamesItsResults) {
  sim::Simulation sim(cubes_world(1), 0);
  testing::SimHand hand(sim);
  BehaviourRegistry registry;
  registry.add(std::make_unique<FindObjectCentroidBehaviour>(parameters(sim.world())));
  BehaviourRequest request;
  request.behaviour = "find_object_centroid";
  request.object_size = 0.025;
  const Vector3 truth = sim.world().objects[0].centroid_in_base();
  request.estimate = truth + Vector3(0.01, -0.01, 0.0);
  const BehaviourOutcome outcome = registry.find(request.behaviour)->run(hand, request);
  ASSERT_TRUE(outcome.succeeded) << outcome.message;
  ASSERT_EQ(outcome.points.count("centroid"), 1u);
  EXPECT_LT((outcome.points.at("centroid") - truth).norm(), 0.003);
  EXPECT_EQ(outcome.contact_points.size(), 4u);
  EXPECT_EQ(outcome.values.count("table_height"), 1u);
}

}  // namespace
}  // namespace proxfusion::exploration

namespace proxfusion::exploration {
namespace {

// cubes_real seed 2: the fingers' base values drift apart during the seed, so by the third cube
// the two inner sensors' balance at 4 cm sat 4-6 mm off the centre (measured before the centre
// came from the grasp: 1.0, 1.6, 4.1, 5.6, 5.0 mm on cubes 0-4). From the grasp: 0.6-0.8 mm. The
// truth is the cube's centre in the arm's own frame (the arm's kinematic error is not the
// behaviour's to remove).
TEST(FindObjectCentroid, UnderFingerDriftTheCentreComesFromTheGraspNotTheBalance) {
  sim::MeshCache meshes;
  const sim::SceneFile file =
      sim::load_scene_file(std::string(PROXFUSION_SOURCE_DIR) + "/deploy/scenes/cubes_real.textproto");
  sim::Simulation sim(sim::build_world(file, 2, meshes), 0);
  testing::SimHand hand(sim);
  for (size_t i = 0; i < 5; ++i) {
    const Vector3 in_arm = sim::centroid_in_arm_frame(sim.world(), sim.world().objects[i]);
    const CentroidResult result =
        find_object_centroid(hand, in_arm + Vector3(0.012, -0.008, 0.004), 0.025, parameters(sim.world()));
    ASSERT_TRUE(result.found) << "cube " << i << ": " << result.message;
    EXPECT_LT((result.centroid - in_arm).norm(), 0.0015) << "cube " << i;
    EXPECT_FALSE(sim.disturbed(i)) << "cube " << i;
  }
}

// Under the reality gap (cubes_real: the arm's kinematic error, the fingers' drift, cross-talk and
// incidence law, cubes of +-0.5 mm and +-2 deg): how far find_object_centroid's centre is from
// the cube's centre in the arm's own frame (where the arm reports the point between its
// fingertips when that truly is on the centre). Prints per seed; run by hand:
//   exploration_core_test --gtest_also_run_disabled_tests --gtest_filter='*RealityGap*'
// PROXFUSION_SEEDS (5) sets the seeds; PROXFUSION_PRINT_CONTACTS=1 prints P0-P3.
TEST(FindObjectCentroid, DISABLED_RealityGapCentreErrorInTheArmsFrame) {
  const int seeds = std::getenv("PROXFUSION_SEEDS") ? std::atoi(std::getenv("PROXFUSION_SEEDS")) : 5;
  for (uint32_t seed = 1; seed <= static_cast<uint32_t>(seeds); ++seed) {
    sim::MeshCache meshes;
    const sim::SceneFile file =
        sim::load_scene_file(std::string(PROXFUSION_SOURCE_DIR) + "/deploy/scenes/cubes_real.textproto");
    sim::World world = sim::build_world(file, seed, meshes);
    // PROXFUSION_NO_DRIFT=1: the same seed without the fingers' base-value drift.
    if (std::getenv("PROXFUSION_NO_DRIFT"))
      std::fill(world.finger_truth.drift_per_s.begin(), world.finger_truth.drift_per_s.end(), 0.0);
    sim::Simulation sim(world, 0);
    testing::SimHand hand(sim);
    for (size_t i = 0; i < sim.world().objects.size(); ++i) {
      const Vector3 in_arm = sim::centroid_in_arm_frame(sim.world(), sim.world().objects[i]);
      const CentroidResult result =
          find_object_centroid(hand, in_arm + Vector3(0.012, -0.008, 0.004), 0.025, parameters(sim.world()));
      if (!result.found) {
        std::printf("seed %u cube %zu: not found: %s\n", seed, i, result.message.c_str());
        continue;
      }
      const Vector3 e = 1000.0 * (result.centroid - in_arm);
      Vector3 com = Vector3::Zero();
      for (const Vector3& p : result.contact_points) com += 0.25 * p;
      if (std::getenv("PROXFUSION_PRINT_CONTACTS")) {
        for (const Vector3& p : result.contact_points) std::printf("   P %.4f %.4f %.4f\n", p.x(), p.y(), p.z());
        std::printf("   truth %.4f %.4f %.4f\n", in_arm.x(), in_arm.y(), in_arm.z());
      }
      const Vector3 ec = 1000.0 * (com - in_arm);
      std::printf("seed %u cube %zu: error (mm) %5.2f (%5.2f %5.2f %5.2f)  COM(P0-P3) %5.2f  disturbed %d\n", seed, i,
                  e.norm(), e.x(), e.y(), e.z(), ec.head<2>().norm(), sim.disturbed(i) ? 1 : 0);
    }
  }
}

}  // namespace
}  // namespace proxfusion::exploration
