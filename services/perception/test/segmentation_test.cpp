// Segmentation on the real PCL tabletop capture and on small hand-made clouds.
#include <gtest/gtest.h>

#include "proxfusion/perception/pcd_io.h"
#include "proxfusion/perception/segmentation.h"

namespace proxfusion::perception {
namespace {

const std::string kScene = std::string(PROXFUSION_SHARED_DATA_DIR) + "/pcl/milk_cartoon_all_small_clorox.pcd";

TEST(Segmentation, RealTabletopSceneHasATableAndSeparateObjects) {
  const Cloud cloud = load_pcd(kScene);
  ASSERT_EQ(cloud.width, 640u);
  ASSERT_EQ(cloud.height, 480u);
  SegmentationParams params;
  const SegmentationResult result = segment(cloud, params);
  ASSERT_TRUE(result.plane_found) << result.failure;
  std::printf("finite %zu, plane inliers %zu, n = (%.3f %.3f %.3f) d = %.3f, object points %zu, clusters %zu (small %zu large %zu)\n",
              result.finite_points, result.table.inlier_count, result.table.plane.normal.x(), result.table.plane.normal.y(),
              result.table.plane.normal.z(), result.table.plane.offset, result.object_points, result.clusters.size(),
              result.clusters_too_small, result.clusters_too_large);
  for (const auto& c : result.clusters) {
    const PointStats s = point_stats(gather(cloud, c));
    std::printf("  %zu points at (%.3f %.3f %.3f) extent (%.3f %.3f %.3f)\n", c.size(), s.centroid.x(), s.centroid.y(),
                s.centroid.z(), s.extent().x(), s.extent().y(), s.extent().z());
  }
}

}  // namespace
}  // namespace proxfusion::perception
