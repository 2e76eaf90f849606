#include "proxfusion/robot_sim/mesh.h"

#include <gtest/gtest.h>

#include <fstream>

namespace proxfusion::sim {
namespace {

TEST(Mesh, BoxRayHitsTheNearFaceWithAnOutwardNormal) {
  MeshBvh bvh(std::make_shared<TriangleMesh>(make_box(Vector3(0.1, 0.1, 0.1))));
  const auto hit = bvh.cast(Vector3(-1, 0, 0.05), Vector3::UnitX(), 5.0);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->distance, 0.95, 1e-6);
  EXPECT_NEAR(hit->normal.x(), -1.0, 1e-6);
  EXPECT_FALSE(bvh.cast(Vector3(-1, 0, 0.05), -Vector3::UnitX(), 5.0).has_value());
  EXPECT_FALSE(bvh.cast(Vector3(-1, 0, 0.05), Vector3::UnitX(), 0.5).has_value());  // beyond reach
}

TEST(Mesh, LoadsTheYcbMugWithItsHandleAlongPlusX) {
  const TriangleMesh mug = load_obj(std::string(PROXFUSION_SHARED_DATA_DIR) + "/ycb/025_mug/mug_visual.obj");
  EXPECT_GT(mug.triangles.size(), 10000u);
  const auto [lo, hi] = mug.bounds();
  EXPECT_NEAR(lo.z(), 0.0, 0.002);             // bottom at z = 0
  EXPECT_GT(hi.x(), -lo.x() + 0.015);          // the handle sticks out along +x
  EXPECT_NEAR(hi.x() - lo.x(), 0.117, 0.005);  // data README: 0.117 x 0.093 x 0.081 m
}

TEST(Mesh, BvhAgreesWithBruteForceOnTheMug) {
  auto mug =
      std::make_shared<TriangleMesh>(load_obj(std::string(PROXFUSION_SHARED_DATA_DIR) + "/ycb/025_mug/mug_visual.obj"));
  MeshBvh bvh(mug);
  for (int k = 0; k < 20; ++k) {
    const double a = k * 0.31;
    const Vector3 origin(0.2 * std::cos(a), 0.2 * std::sin(a), 0.01 + 0.003 * k);
    const Vector3 direction = (Vector3(0, 0, 0.04) - origin).normalized();
    double brute = 1e9;
    for (const auto& t : mug->triangles) {
      const auto d = intersect_triangle(origin, direction, mug->vertices[t[0]].cast<double>(),
                                        mug->vertices[t[1]].cast<double>(), mug->vertices[t[2]].cast<double>());
      if (d) brute = std::min(brute, *d);
    }
    const auto hit = bvh.cast(origin, direction, 1.0);
    ASSERT_TRUE(hit.has_value());
    EXPECT_NEAR(hit->distance, brute, 1e-6);
  }
}

TEST(Mesh, ObjWithABadFaceNamesTheLine) {
  const std::string path = std::string(::testing::TempDir()) + "/bad.obj";
  FILE* f = std::fopen(path.c_str(), "w");
  std::fputs("v 0 0 0\nv 1 0 0\nf 1 2 7\n", f);
  std::fclose(f);
  try {
    load_obj(path);
    FAIL();
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(":3:"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace proxfusion::sim

namespace proxfusion::sim {
namespace {
TEST(Mesh, GeneratedShapesAreClosedAndWoundOutward) {
  EXPECT_TRUE(make_box(Vector3(0.1, 0.2, 0.3)).closed_outward);
  EXPECT_TRUE(make_cylinder(0.1, 0.2, 16).closed_outward);
  TriangleMesh inside_out = make_box(Vector3(0.1, 0.1, 0.1));
  for (auto& t : inside_out.triangles) std::swap(t[1], t[2]);
  const std::string path = std::string(::testing::TempDir()) + "/inside_out.obj";
  {
    std::ofstream out(path);
    for (const auto& v : inside_out.vertices) out << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
    for (const auto& t : inside_out.triangles) out << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  }
  EXPECT_FALSE(load_obj(path).closed_outward);  // wound inward: must be drawn double-sided
}
}  // namespace
}  // namespace proxfusion::sim
