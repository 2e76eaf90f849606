// Segmentation: the real PCL tabletop capture, organized and unorganized clouds with NaNs, and the
// geometry underneath (plane transforms, outline, exact Euclidean clustering).
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <set>

#include "proxfusion/perception/pcd_io.h"
#include "proxfusion/perception/segmentation.h"
#include "support/synthetic_scene.h"

namespace proxfusion::perception {
namespace {

const std::string kData = std::string(PROXFUSION_SHARED_DATA_DIR) + "/pcl/";

TEST(Segmentation, RealTabletopSceneHasATableAndTheMilkCartonIsAClusterOfItsOwn) {
  const Cloud cloud = load_pcd(kData + "milk_cartoon_all_small_clorox.pcd");
  ASSERT_EQ(cloud.width, 640u);
  ASSERT_EQ(cloud.height, 480u);
  const SegmentationResult result = segment(cloud, SegmentationParams{});
  ASSERT_TRUE(result.plane_found) << result.failure;
  // The table fills most of the view; its normal points to the sensor (the origin).
  EXPECT_GT(result.table.inlier_count, result.finite_points / 2);
  EXPECT_GT(result.table.plane.distance(Vector3::Zero()), 0.3);
  EXPECT_NEAR(result.table.plane.normal.norm(), 1.0, 1e-9);

  // milk.pcd is the carton cut out of this very capture: the scene points within 1 mm of a model
  // point are the carton, and they must make one cluster holding nothing else of size.
  const Cloud milk = load_pcd(kData + "milk.pcd");
  std::set<std::tuple<int, int, int>> model_cells;
  for (const CloudPoint& p : milk.points) {
    if (is_finite(p)) model_cells.emplace(std::lround(p.x * 1000), std::lround(p.y * 1000), std::lround(p.z * 1000));
  }
  const auto is_milk = [&](const CloudPoint& p) {
    return model_cells.count({std::lround(p.x * 1000), std::lround(p.y * 1000), std::lround(p.z * 1000)}) > 0;
  };
  size_t milk_in_objects = 0;
  const std::vector<int>* carton = nullptr;
  size_t carton_milk = 0;
  for (const auto& cluster : result.clusters) {
    size_t n = 0;
    for (int i : cluster) n += is_milk(cloud.points[static_cast<size_t>(i)]) ? 1 : 0;
    milk_in_objects += n;
    if (n > carton_milk) {
      carton_milk = n;
      carton = &cluster;
    }
  }
  ASSERT_NE(carton, nullptr);
  EXPECT_GT(carton_milk, 0.95 * static_cast<double>(milk_in_objects)) << "the carton is split";
  EXPECT_GT(static_cast<double>(carton_milk), 0.9 * static_cast<double>(carton->size()))
      << "the carton is merged with others";
  // Beside it, the other objects of the scene are clusters of their own.
  const size_t large = static_cast<size_t>(std::count_if(result.clusters.begin(), result.clusters.end(),
                                                         [](const std::vector<int>& c) { return c.size() > 5000; }));
  EXPECT_GE(large, 3u);
  std::printf(
      "real scene: %zu finite points, table %zu inliers, %zu object points, %zu clusters (%zu over 5000 points); "
      "carton cluster %zu points, %.1f%% of them from milk.pcd, holding %.1f%% of milk.pcd's points above the table\n",
      result.finite_points, result.table.inlier_count, result.object_points, result.clusters.size(), large,
      carton->size(), 100.0 * static_cast<double>(carton_milk) / static_cast<double>(carton->size()),
      100.0 * static_cast<double>(carton_milk) / static_cast<double>(milk_in_objects));
}

TEST(Segmentation, AnUnorganizedShuffledCloudWithNaNsGivesTheSameObjects) {
  testing::SyntheticScene scene = testing::tabletop_scene(2);
  scene.floor = false;  // beyond the table: no return (NaN)
  const auto cubes = testing::add_cubes(&scene, 4, 2);
  const Cloud organized = testing::render(scene).cloud;
  Cloud unorganized = organized;  // NaNs kept, order lost
  std::mt19937 rng(4);
  std::shuffle(unorganized.points.begin(), unorganized.points.end(), rng);
  unorganized.width = static_cast<uint32_t>(unorganized.points.size());
  unorganized.height = 1;
  const SegmentationResult a = segment(organized, SegmentationParams{});
  const SegmentationResult b = segment(unorganized, SegmentationParams{});
  ASSERT_TRUE(a.plane_found && b.plane_found);
  EXPECT_LT((a.table.plane.normal - b.table.plane.normal).norm(), 0.01);
  EXPECT_NEAR(a.table.plane.offset, b.table.plane.offset, 0.003);
  EXPECT_EQ(a.clusters.size(), cubes.size());
  EXPECT_EQ(b.clusters.size(), cubes.size());
  EXPECT_GT(count_finite(organized), 0u);
  EXPECT_LT(count_finite(organized), organized.size());  // the sky beyond the floor: NaN
}

TEST(Segmentation, AFewPointsAreNotATable) {
  Cloud cloud;
  for (int i = 0; i < 100; ++i) cloud.points.push_back(CloudPoint{0.01f * i, 0.f, 1.f, 0});
  cloud.width = 100;
  cloud.height = 1;
  const SegmentationResult result = segment(cloud, SegmentationParams{});
  EXPECT_FALSE(result.plane_found);
  EXPECT_NE(result.failure.find("finite points"), std::string::npos) << result.failure;
}

TEST(Segmentation, ObjectsOffTheTableAreNotObjects) {
  testing::SyntheticScene scene = testing::tabletop_scene(3);
  scene.table_size = Eigen::Vector2d(0.5, 0.5);
  scene.floor = false;
  testing::SceneObject post;  // standing on the floor 15 cm beyond the far edge, 25 cm above the table top
  post.box_size = Vector3(0.1, 0.1, 1.0);
  post.X_WorldObject = make_pose_rpy(Vector3(0.15, 0.0, scene.floor_height), 0, 0, 0);
  scene.objects.push_back(post);
  testing::add_cubes(&scene, 1, 3, 0.025, 0.05);
  const testing::RenderedScene rendered = testing::render(scene);
  ASSERT_GT(testing::count_pixels(rendered, 0, [](const Eigen::Vector3f& p) { return p.z() > 0.76f; }), 100)
      << "the post is in view above the table's height";
  const SegmentationResult result = segment(rendered.cloud, SegmentationParams{});
  ASSERT_TRUE(result.plane_found);
  ASSERT_EQ(result.clusters.size(), 1u);
  for (int i : result.clusters[0]) EXPECT_EQ(rendered.object_of_pixel[static_cast<size_t>(i)], 1);  // the cube
}

TEST(Segmentation, APlaneMovesWithItsFrame) {
  Plane plane;  // z = 0.2 in A
  plane.normal = Vector3::UnitZ();
  plane.offset = -0.2;
  const Isometry3 X_BA = make_pose_rpy(Vector3(1, 2, 3), 0.3, -0.2, 0.5);
  const Plane in_b = plane.transformed(X_BA);
  for (const Vector3& p_A : {Vector3(0, 0, 0.2), Vector3(1, -1, 0.2), Vector3(0.3, 0.4, 0.5)}) {
    EXPECT_NEAR(in_b.distance(X_BA * p_A), plane.distance(p_A), 1e-12);
  }
}

TEST(Geometry, ConvexHullAndInsideTest) {
  std::vector<Eigen::Vector2d> points = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0.5}, {0.2, 0.8}, {1, 0.5}};
  const auto hull = convex_hull(points);
  EXPECT_EQ(hull.size(), 4u);
  EXPECT_TRUE(inside_convex(hull, {0.5, 0.5}));
  EXPECT_TRUE(inside_convex(hull, {0.99, 0.01}));
  EXPECT_TRUE(inside_convex(hull, {0.0, 0.5}));  // on the boundary
  EXPECT_FALSE(inside_convex(hull, {1.01, 0.5}));
  EXPECT_FALSE(inside_convex(hull, {-0.2, -0.2}));
  EXPECT_FALSE(inside_convex(hull, {0.5, 1.2}));
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 2);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector2d p(u(rng), u(rng));
    EXPECT_EQ(inside_convex(hull, p), p.x() >= 0 && p.x() <= 1 && p.y() >= 0 && p.y() <= 1) << p.transpose();
  }
}

// Brute force single linkage, to check the grid version against.
std::vector<int> brute_force_labels(const Points& points, double radius) {
  std::vector<int> parent(points.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> find = [&](int i) {
    return parent[static_cast<size_t>(i)] == i ? i
                                               : parent[static_cast<size_t>(i)] = find(parent[static_cast<size_t>(i)]);
  };
  for (size_t i = 0; i < points.size(); ++i) {
    for (size_t j = i + 1; j < points.size(); ++j) {
      if ((points[i] - points[j]).norm() <= radius)
        parent[static_cast<size_t>(find(static_cast<int>(i)))] = find(static_cast<int>(j));
    }
  }
  std::vector<int> labels(points.size());
  for (size_t i = 0; i < points.size(); ++i) labels[i] = find(static_cast<int>(i));
  return labels;
}

TEST(Clustering, GridClustersAreExactlyTheSingleLinkageClusters) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.f, 0.3f);
  Points points;
  for (int i = 0; i < 1500; ++i) points.emplace_back(u(rng), u(rng), u(rng) * 0.2f);
  for (double radius : {0.005, 0.012, 0.02}) {
    const auto clusters = euclidean_clusters(points, radius);
    const std::vector<int> truth = brute_force_labels(points, radius);
    size_t total = 0;
    std::set<int> seen_labels;
    for (const auto& cluster : clusters) {
      total += cluster.size();
      for (int i : cluster) EXPECT_EQ(truth[static_cast<size_t>(i)], truth[static_cast<size_t>(cluster.front())]);
      EXPECT_TRUE(seen_labels.insert(truth[static_cast<size_t>(cluster.front())]).second) << "a cluster split in two";
    }
    EXPECT_EQ(total, points.size());
    EXPECT_EQ(clusters.size(), std::set<int>(truth.begin(), truth.end()).size()) << "radius " << radius;
  }
}

}  // namespace
}  // namespace proxfusion::perception
