#include "proxfusion/robot_sim/scene.h"

#include <gtest/gtest.h>

#include <fstream>

#include "sim_test_helpers.h"

namespace proxfusion::sim {
namespace {

std::string write_scene(const std::string& name, const std::string& text) {
  const std::string path = std::string(::testing::TempDir()) + "/" + name + ".textproto";
  std::ofstream(path) << text;
  return path;
}

std::string error_building(const std::string& path) {
  try {
    MeshCache meshes;
    build_world(load_scene_file(path), 1, meshes);
  } catch (const ConfigError& error) {
    return error.what();
  }
  return {};
}

TEST(SceneFile, UnknownObjectTypeNamesFileLineAndField) {
  const std::string path =
      write_scene("unknown", "name: \"x\"\nobject {\n  id: \"ball\"\n  sphere { radius: 0.1 }\n}\n");
  const std::string error = error_building(path);
  EXPECT_NE(error.find(path + ":4:"), std::string::npos) << error;
  EXPECT_NE(error.find("sphere"), std::string::npos) << error;
}

TEST(SceneFile, NegativeSizeNamesFileLineAndField) {
  const std::string path = write_scene(
      "negative", "name: \"x\"\nobject {\n  id: \"cube\"\n  box { size_x: -0.1 size_y: 0.1 size_z: 0.1 }\n}\n");
  const std::string error = error_building(path);
  EXPECT_NE(error.find(path + ":4:"), std::string::npos) << error;
  EXPECT_NE(error.find("object[0].box.size_x"), std::string::npos) << error;
}

TEST(SceneFile, MissingMeshNamesFileLineAndField) {
  const std::string path = write_scene(
      "missing", "name: \"x\"\nobject {\n  id: \"mug\"\n  mesh {\n    path: \"/nonexistent/mug.obj\"\n  }\n}\n");
  const std::string error = error_building(path);
  EXPECT_NE(error.find(path + ":5:"), std::string::npos) << error;
  EXPECT_NE(error.find("object[0].mesh.path"), std::string::npos) << error;
}

TEST(SceneFile, ObjectWithoutAShapeIsRejected) {
  const std::string path = write_scene("shapeless", "name: \"x\"\nobject {\n  id: \"ghost\"\n}\n");
  EXPECT_NE(error_building(path).find("has no shape"), std::string::npos);
}

TEST(SceneFile, ImpossibleLayoutIsRejected) {
  const std::string path = write_scene("crowded", R"(name: "x"
random_layout {
  template_object { id: "cube" box { size_x: 0.025 size_y: 0.025 size_z: 0.025 } }
  count: 50 x_min: 0.5 x_max: 0.6 y_min: 0 y_max: 0.1 min_spacing: 0.1
})");
  EXPECT_NE(error_building(path).find("cannot place"), std::string::npos);
}

// Found in review while writing the scene fuzz target (no sanitizer reports them): ranges the
// schema cannot check (a minimum above its maximum) went to std::uniform_real_distribution and
// std::clamp, whose preconditions they break; each is an error naming the field now.
TEST(SceneFile, EmptyRangesAreRejectedNamingTheField) {
  const std::string cube = "template_object { id: \"cube\" box { size_x: 0.025 size_y: 0.025 size_z: 0.025 } }";
  const struct {
    std::string text;
    std::string field;
  } cases[] = {
      {"random_layout { " + cube + " count: 1 x_min: 0.6 x_max: 0.5 y_min: 0 y_max: 0.1 }", "random_layout[0].x_max"},
      {"random_layout { " + cube + " count: 1 x_min: 0.5 x_max: 0.6 y_min: 0.1 y_max: 0 }", "random_layout[0].y_max"},
      {"random_layout { " + cube + " count: 1 x_min: 0.5 x_max: 0.6 yaw_min: 1 yaw_max: 0 }",
       "random_layout[0].yaw_max"},
      {"object { id: \"b\" box { size_x: 0.1 size_y: 0.1 size_z: 0.1 } }\n"
       "random_pose { object_id: \"b\" yaw_min: 0.5 yaw_max: -0.5 }",
       "random_pose[0].yaw_max"},
      {"robot { gripper { geometry { min_width: 0.2 max_width: 0.1 } } }", "robot.gripper.geometry.min_width"},
      {"robot { workspace_min { x: 0.5 y: 0 z: 0 } workspace_max { x: 0.4 y: 1 z: 1 } }", "robot.workspace_max"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    const std::string error = error_building(write_scene("empty_range", "name: \"x\"\n" + c.text + "\n"));
    EXPECT_NE(error.find("empty_range.textproto:"), std::string::npos) << error;
    EXPECT_NE(error.find("field '" + c.field + "'"), std::string::npos) << error;
  }
}

TEST(SceneFile, TheSameSeedGivesTheSameLayoutAndAnotherSeedAnother) {
  const World a = testing::load_world("cubes", 3), b = testing::load_world("cubes", 3),
              c = testing::load_world("cubes", 4);
  ASSERT_EQ(a.objects.size(), 7u);
  for (size_t i = 0; i < a.objects.size(); ++i) {
    EXPECT_TRUE(a.objects[i].X_BaseObject.isApprox(b.objects[i].X_BaseObject));
  }
  EXPECT_FALSE(a.objects[0].X_BaseObject.isApprox(c.objects[0].X_BaseObject));
  EXPECT_FALSE(a.tag.X_WristTag_true.isApprox(c.tag.X_WristTag_true));
}

TEST(SceneFile, TheMugSceneHasTheCubesRobotSoACalibrationOnTheCubesHoldsForTheMug) {
  // The main job calibrates on the cubes, then switches to the mug with the same seed.
  for (uint32_t seed : {1u, 5u}) {
    const World cubes = testing::load_world("cubes", seed), mug = testing::load_world("mug", seed);
    EXPECT_TRUE(cubes.tag.X_WristTag_true.isApprox(mug.tag.X_WristTag_true, 1e-12)) << "seed " << seed;
    EXPECT_TRUE(cubes.tag.X_WristTag_nominal.isApprox(mug.tag.X_WristTag_nominal, 1e-12));
    EXPECT_TRUE(cubes.X_BaseCamera.isApprox(mug.X_BaseCamera, 1e-12));
    EXPECT_EQ(cubes.intrinsics.fx, mug.intrinsics.fx);
    const auto& a = cubes.robot.gripper;
    const auto& b = mug.robot.gripper;
    EXPECT_EQ(a.finger_length, b.finger_length);
    EXPECT_EQ(a.min_width, b.min_width);
    EXPECT_EQ(a.max_width, b.max_width);
    EXPECT_TRUE(cubes.robot.home_position.isApprox(mug.robot.home_position));
    EXPECT_EQ(cubes.robot.home_width, mug.robot.home_width);
  }
}

TEST(SceneFile, CubesRestOnTheTableAndAreSpacedForTheGripper) {
  const World world = testing::load_world("cubes", 2);
  for (size_t i = 0; i < world.objects.size(); ++i) {
    EXPECT_NEAR(world.objects[i].X_BaseObject.translation().z(), world.table.top_z, 1e-12);
    EXPECT_NEAR(world.objects[i].centroid_in_base().z(), 0.0125, 1e-12);
    for (size_t j = 0; j < i; ++j) {
      const Vector3 d = world.objects[i].X_BaseObject.translation() - world.objects[j].X_BaseObject.translation();
      EXPECT_GE(d.head<2>().norm(), 0.13);
    }
  }
}

TEST(SceneFile, StackedBlocksRestOnEachOther) {
  const World world = testing::load_world("staircase");
  EXPECT_NEAR(world.objects[1].X_BaseObject.translation().z(), 0.03, 1e-12);
  EXPECT_NEAR(world.objects[2].X_BaseObject.translation().z(), 0.06, 1e-12);
}

}  // namespace
}  // namespace proxfusion::sim
