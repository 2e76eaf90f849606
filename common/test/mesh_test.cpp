// The shared mesh library: OBJ reading, primitives, ray casting, z-buffer rendering, sampling.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "proxfusion/mesh/depth_render.h"
#include "proxfusion/mesh/ray_cast.h"
#include "proxfusion/mesh/surface_distance.h"
#include "proxfusion/mesh/triangle_mesh.h"

namespace proxfusion::mesh {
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

TEST(SurfaceDistance, PointsOffABoxAreTheirDistanceToItsNearestFaceEdgeOrCorner) {
  const SurfaceDistance box(make_box(Vector3(0.1, 0.1, 0.1)),
                            0.02);  // x, y in [-0.05, 0.05], z in [0, 0.1]; float vertices
  EXPECT_NEAR(box.distance(Vector3(0.0, 0.0, 0.13)), 0.03, 1e-6);                      // above the top face
  EXPECT_NEAR(box.distance(Vector3(0.0, 0.0, 0.04)), 0.04, 1e-6);                      // inside: to the bottom
  EXPECT_NEAR(box.distance(Vector3(0.08, 0.0, 0.1 + 0.04)), 0.05, 1e-6);               // off an edge
  EXPECT_NEAR(box.distance(Vector3(0.06, 0.06, -0.01)), std::sqrt(3.0) * 0.01, 1e-6);  // off a corner
  EXPECT_NEAR(box.distance(Vector3(0.5, 0.0, 0.05)), 0.45, 1e-6);                      // far outside the grid
}

TEST(SurfaceDistance, AgreesWithBruteForceOnTheMug) {
  const TriangleMesh mug = load_obj(std::string(PROXFUSION_SHARED_DATA_DIR) + "/ycb/025_mug/mug_visual.obj");
  const SurfaceDistance fast(mug, 0.008);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.09, 0.09), h(-0.02, 0.11);
  for (int n = 0; n < 60; ++n) {
    const Vector3 p(u(rng), u(rng), h(rng));
    double best = 1e9;
    for (const auto& t : mug.triangles) {
      best = std::min(
          best, squared_distance_to_triangle(p, mug.vertices[t[0]].cast<double>(), mug.vertices[t[1]].cast<double>(),
                                             mug.vertices[t[2]].cast<double>()));
    }
    EXPECT_NEAR(fast.distance(p), std::sqrt(best), 1e-9) << p.transpose();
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
}  // namespace proxfusion::mesh

namespace proxfusion::mesh {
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
}  // namespace proxfusion::mesh

namespace proxfusion::mesh {
namespace {

TEST(Mesh, ABadObjFileNamesItsFileAndLine) {
  const std::string path = ::testing::TempDir() + "/mesh_bad_index.obj";
  std::ofstream(path) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n";
  try {
    load_obj(path);
    FAIL() << "loaded";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(path + ":5:"), std::string::npos) << error.what();
  }
}

// Found in review while writing the scene fuzz target: a scene's mesh scale of 1e300 made
// infinite vertices, NaN triangle centres and a BVH built by sorting NaNs.
TEST(Mesh, AVertexOutOfRangeOnceScaledNamesTheFileAndLine) {
  const std::string path = ::testing::TempDir() + "/mesh_scaled.obj";
  std::ofstream(path) << "v 0 0 0\nv -1 0 0\nv 0 1 0\nf 1 2 3\n";
  EXPECT_EQ(load_obj(path, 1e30).vertices.size(), 3u);  // still a float
  try {
    load_obj(path, 1e300);
    FAIL() << "loaded";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(path + ":2: vertex out of range"), std::string::npos) << error.what();
  }
}

TEST(Mesh, ObjReaderFansPolygonsAndResolvesNegativeAndSlashedIndices) {
  const std::string path = ::testing::TempDir() + "/mesh_quad.obj";
  std::ofstream(path) << "# a unit quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 -2/5/1 -1\n";
  const TriangleMesh quad = load_obj(path, 2.0);
  ASSERT_EQ(quad.triangles.size(), 2u);
  EXPECT_EQ(quad.triangles[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_FLOAT_EQ(quad.vertices[2].x(), 2.0f);  // scaled
  EXPECT_FALSE(quad.closed_outward);
}

TEST(Mesh, ABoxSeenFromAboveShowsOnlyItsTop) {
  const TriangleMesh box = make_box(Vector3(0.1, 0.1, 0.05));
  const auto points =
      render_visible_points(box, look_at(Vector3(0, 0.0001, 1.0), Vector3::Zero(), Vector3::UnitY()), PinholeCamera{});
  ASSERT_GT(points.size(), 1000u);  // ~ (0.1 m * 570 px / 0.95 m)^2
  for (const Eigen::Vector3f& p : points) {
    EXPECT_NEAR(p.z(), 0.05, 1e-4);
    EXPECT_LE(std::abs(p.x()), 0.0501);
  }
}

TEST(Mesh, DepthOfAWallFacingTheCameraIsItsDistanceAndNearGeometryIsClipped) {
  PinholeCamera camera;
  camera.width = 64;
  camera.height = 48;
  camera.cx = 31.5;
  camera.cy = 23.5;
  const TriangleMesh wall = make_quad(10.0, 10.0);  // z = 0, facing +z
  const Isometry3 X_WallCamera = look_at(Vector3(0, 0, 2.0), Vector3::Zero(), Vector3::UnitY());
  const std::vector<float> depth = render_depth(wall, X_WallCamera, camera);
  ASSERT_EQ(depth.size(), 64u * 48u);
  for (float z : depth) EXPECT_NEAR(z, 2.0f, 1e-5f);
  // A camera 1 cm from the wall is inside the near plane: nothing is drawn.
  const std::vector<float> too_near = render_depth(wall, look_at(Vector3(0, 0, 0.01), Vector3::Zero()), camera);
  for (float z : too_near) EXPECT_EQ(z, 0.0f);
}

TEST(Mesh, ZBufferKeepsTheNearestOfTwoTriangles) {
  PinholeCamera camera;
  camera.width = 16;
  camera.height = 16;
  camera.cx = camera.cy = 7.5;
  ZBuffer zbuffer;
  zbuffer.reset(camera);
  std::vector<int> owner(zbuffer.size(), -1);
  const auto draw = [&](float z, int id) {
    zbuffer.draw(Eigen::Vector3f(-5, -5, z), Eigen::Vector3f(5, -5, z), Eigen::Vector3f(0, 5, z),
                 [&](size_t p) { owner[p] = id; });
  };
  draw(3.0f, 1);
  draw(1.0f, 2);
  draw(2.0f, 3);  // behind triangle 2 everywhere
  const size_t centre = 8 * 16 + 8;
  EXPECT_EQ(owner[centre], 2);
  EXPECT_NEAR(zbuffer.depth(centre), 1.0f, 1e-6f);
}

TEST(Mesh, SurfaceSamplesAreSpreadInProportionToArea) {
  // A 0.2 x 0.1 x 0.05 box: the top face holds 0.02 of its 0.07 m^2.
  const TriangleMesh box = make_box(Vector3(0.2, 0.1, 0.05));
  std::mt19937_64 rng(7);
  const auto samples = sample_surface(box, 20000, rng);
  ASSERT_EQ(samples.size(), 20000u);
  int top = 0;
  for (const SurfacePoint& s : samples) {
    EXPECT_LE(std::abs(s.position.x()), 0.1001f);
    EXPECT_LE(std::abs(s.position.y()), 0.0501f);
    if (s.normal.z() > 0.5f) {
      ++top;
      EXPECT_NEAR(s.position.z(), 0.05f, 1e-6f);
    }
  }
  EXPECT_NEAR(top / 20000.0, 0.02 / 0.07, 0.015);
  std::mt19937_64 same(7);
  EXPECT_EQ(sample_surface(box, 10, same)[3].position, samples[3].position);  // seeded: reproducible
  EXPECT_TRUE(sample_surface(TriangleMesh{}, 10, rng).empty());
}

TEST(Mesh, TransformedMovesVerticesAndKeepsAClosedMeshClosed) {
  const TriangleMesh box = make_box(Vector3(0.1, 0.1, 0.1));
  const Isometry3 X_AM = make_pose_rpy(Vector3(1, 2, 3), 0.1, 0.2, 0.3);
  const TriangleMesh moved = transformed(box, X_AM);
  ASSERT_EQ(moved.vertices.size(), box.vertices.size());
  EXPECT_TRUE(moved.vertices[5].isApprox((X_AM * box.vertices[5].cast<double>()).cast<float>(), 1e-6f));
  EXPECT_TRUE(moved.closed_outward);
  Isometry3 mirror = Isometry3::Identity();
  mirror.linear()(0, 0) = -1;
  EXPECT_FALSE(transformed(box, mirror).closed_outward);
}

TEST(Mesh, BvhCastIgnoresHitsNearerThanTheMinimumDistance) {
  MeshBvh bvh(std::make_shared<TriangleMesh>(make_box(Vector3(0.1, 0.1, 0.1))));
  // From the box's centre: the far faces only, at 5 cm.
  const auto hit = bvh.cast(Vector3(0, 0, 0.05), Vector3::UnitX(), 1.0, 1e-9);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->distance, 0.05, 1e-6);
  EXPECT_FALSE(bvh.cast(Vector3(0, 0, 0.05), Vector3::UnitX(), 1.0, 0.06).has_value());
  EXPECT_TRUE(bvh.bounds().contains(Eigen::Vector3f(0, 0, 0.05f)));
}

}  // namespace
}  // namespace proxfusion::mesh
