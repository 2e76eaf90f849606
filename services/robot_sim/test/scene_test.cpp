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

TEST(SceneFile, TheBasketScenesHaveTheCubesRobot) {
  for (const char* name : {"basket", "basket_empty", "basket_two", "basket_soup_can", "basket_on_table"}) {
    const World cubes = testing::load_world("cubes", 3), basket = testing::load_world(name, 3);
    EXPECT_TRUE(cubes.tag.X_WristTag_true.isApprox(basket.tag.X_WristTag_true, 1e-12)) << name;
    EXPECT_TRUE(cubes.X_BaseCamera.isApprox(basket.X_BaseCamera, 1e-12)) << name;
    EXPECT_EQ(cubes.robot.gripper.max_width, basket.robot.gripper.max_width) << name;
    EXPECT_TRUE(cubes.robot.home_position.isApprox(basket.robot.home_position)) << name;
  }
}

// Objects inside a basket stand on its floor, clear of its walls and of each other, at a place
// and turn that changes with the seed; they move with the basket.
TEST(SceneFile, ObjectsInsideABasketStandOnItsFloorClearOfTheWallsAndEachOther) {
  std::vector<Vector3> shaker_places;
  for (uint32_t seed = 1; seed <= 40; ++seed) {
    for (const char* name : {"basket_two", "basket_on_table"}) {
      const World world = testing::load_world(name, seed);
      const SimObject& basket = world.objects[0];
      ASSERT_TRUE(basket.is_container());
      std::vector<const SimObject*> inside;
      for (const auto& o : world.objects) {
        if (&o != &basket) inside.push_back(&o);
      }
      for (const SimObject* o : inside) {
        const Isometry3 X_BasketObject = basket.X_BaseObject.inverse() * o->X_BaseObject;
        const Vector3 p = X_BasketObject.translation();
        EXPECT_NEAR(p.z(), 0.005, 1e-9) << name << " seed " << seed;  // on the 5 mm floor
        EXPECT_NEAR(X_BasketObject.linear()(2, 2), 1.0, 1e-9);        // upright
        const double r = o->footprint_radius();
        EXPECT_GE(p.x() - r, basket.inner_min.x() + 0.004 - 1e-9) << o->id << " seed " << seed;
        EXPECT_LE(p.x() + r, basket.inner_max.x() - 0.004 + 1e-9) << o->id << " seed " << seed;
        EXPECT_GE(p.y() - r, basket.inner_min.y() + 0.004 - 1e-9) << o->id << " seed " << seed;
        EXPECT_LE(p.y() + r, basket.inner_max.y() - 0.004 + 1e-9) << o->id << " seed " << seed;
        if (std::string(name) == "basket_two" && o->id == "salt_shaker") shaker_places.push_back(p);
      }
      if (inside.size() == 2) {
        const double gap = (inside[0]->X_BaseObject.translation() - inside[1]->X_BaseObject.translation()).norm();
        EXPECT_GE(gap, inside[0]->footprint_radius() + inside[1]->footprint_radius() + 0.04 - 1e-9)
            << seed;  // basket_two: object_gap
      }
    }
  }
  // Spread over the floor, not one place.
  double x_min = 1, x_max = -1;
  for (const auto& p : shaker_places) {
    x_min = std::min(x_min, p.x());
    x_max = std::max(x_max, p.x());
  }
  EXPECT_GT(x_max - x_min, 0.08);
  // The basket on the table moves with the seed, and its shaker with it.
  EXPECT_FALSE(testing::load_world("basket_on_table", 1)
                   .objects[0]
                   .X_BaseObject.isApprox(testing::load_world("basket_on_table", 2).objects[0].X_BaseObject));
}

TEST(SceneFile, InsideErrorsNameTheField) {
  const std::string basket = "object { id: \"bk\" basket { size_x: 0.1 size_y: 0.1 size_z: 0.05 } }\n";
  const std::string box = "object { id: \"bx\" box { size_x: 0.05 size_y: 0.05 size_z: 0.05 } }\n";
  const struct {
    std::string text, field, reason;
  } cases[] = {
      {"object { id: \"s\" inside: \"bk\" cylinder { radius: 0.01 height: 0.02 } }", "object[0].inside",
       "no object 'bk'"},
      {box + "object { id: \"s\" inside: \"bx\" cylinder { radius: 0.01 height: 0.02 } }", "object[1].inside",
       "not a basket"},
      {basket + "object { id: \"s\" inside: \"bk\" cylinder { radius: 0.01 height: 0.02 } pose { translation { x: 0.04 "
                "} } }",
       "object[1].pose", "does not fit"},
      {basket + "object { id: \"s\" inside: \"bk\" cylinder { radius: 0.06 height: 0.02 } }\n"
                "random_pose { object_id: \"s\" anywhere_inside: true }",
       "random_pose[0].object_id", "does not fit"},
      {basket + "object { id: \"s\" cylinder { radius: 0.01 height: 0.02 } }\n"
                "random_pose { object_id: \"s\" anywhere_inside: true }",
       "random_pose[0].anywhere_inside", "not inside a basket"},
      // Two 5 cm discs on a 9 cm floor: the second cannot clear the first.
      {basket + "object { id: \"s\" inside: \"bk\" cylinder { radius: 0.025 height: 0.02 } }\n" +
           "object { id: \"t\" inside: \"bk\" cylinder { radius: 0.025 height: 0.02 } pose { translation { x: -0.01 } "
           "} }\n"
           "random_pose { object_id: \"s\" anywhere_inside: true }\nrandom_pose { object_id: \"t\" anywhere_inside: "
           "true }",
       "random_pose[0].object_id", "no room"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.text);
    const std::string error = error_building(write_scene("inside", "name: \"x\"\n" + c.text + "\n"));
    EXPECT_NE(error.find("field '" + c.field + "'"), std::string::npos) << error;
    EXPECT_NE(error.find(c.reason), std::string::npos) << error;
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
