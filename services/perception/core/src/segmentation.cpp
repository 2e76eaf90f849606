// Segmentation: RANSAC plane with PCL (pcl::SACSegmentation) on a strided subset, then one pass
// over every point (table inliers, object candidates inside the outline), then Euclidean
// clustering of the candidates (euclidean_clusters, clustering.cpp).
#include "proxfusion/perception/segmentation.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "proxfusion/perception/features.h"

namespace proxfusion::perception {

namespace {
double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}
}  // namespace

SegmentationResult segment(const Cloud& cloud, const SegmentationParams& params) {
  quiet_pcl();
  auto start = std::chrono::steady_clock::now();
  SegmentationResult result;
  result.finite_points = count_finite(cloud);

  // 1. The plane, on a subset: every stride-th row and column (organized) or point (unorganized).
  pcl::PointCloud<pcl::PointXYZ>::Ptr subset(new pcl::PointCloud<pcl::PointXYZ>);
  const size_t stride = static_cast<size_t>(std::max(1, params.plane_stride));
  if (cloud.organized() && cloud.width > 0) {
    subset->reserve(cloud.size() / (stride * stride) + 1);
    for (size_t r = 0; r < cloud.height; r += stride) {
      for (size_t c = 0; c < cloud.width; c += stride) {
        const CloudPoint& p = cloud.points[r * cloud.width + c];
        if (is_finite(p)) subset->push_back(pcl::PointXYZ(p.x, p.y, p.z));
      }
    }
  } else {
    subset->reserve(cloud.size() / (stride * stride) + 1);
    for (size_t i = 0; i < cloud.size(); i += stride * stride) {
      const CloudPoint& p = cloud.points[i];
      if (is_finite(p)) subset->push_back(pcl::PointXYZ(p.x, p.y, p.z));
    }
  }
  if (subset->size() < static_cast<size_t>(params.min_plane_inliers)) {
    result.failure = "only " + std::to_string(subset->size()) + " finite points for the plane fit (need " +
                     std::to_string(params.min_plane_inliers) + ")";
    return result;
  }
  pcl::SACSegmentation<pcl::PointXYZ> sac;  // deterministic: PCL seeds its generator with a constant
  sac.setOptimizeCoefficients(true);
  sac.setModelType(pcl::SACMODEL_PLANE);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setDistanceThreshold(params.plane_distance_m);
  sac.setMaxIterations(params.plane_max_iterations);
  sac.setInputCloud(subset);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  sac.segment(inliers, coefficients);
  if (coefficients.values.size() != 4 || inliers.indices.size() < static_cast<size_t>(params.min_plane_inliers)) {
    result.failure = "no plane with " + std::to_string(params.min_plane_inliers) + " inliers (best " +
                     std::to_string(inliers.indices.size()) + " of " + std::to_string(subset->size()) + ")";
    return result;
  }
  Table& table = result.table;
  Vector3 normal(coefficients.values[0], coefficients.values[1], coefficients.values[2]);
  const double norm = normal.norm();
  table.plane.normal = normal / norm;
  table.plane.offset = coefficients.values[3] / norm;
  if (table.plane.distance(params.viewpoint) < 0) {  // objects stand on the sensor's side
    table.plane.normal = -table.plane.normal;
    table.plane.offset = -table.plane.offset;
  }

  // 2. The outline: convex hull of the table's inliers in plane coordinates. The table is the
  // largest connected part of the inliers (anything else crossing the plane's height is not
  // table). Only the farthest inlier from their centre in each of 720 directions can be a hull
  // vertex worth having (one missed between two moves the outline well under 1 mm at 1 m).
  {
    // Connectivity is a coarse question: one representative inlier per cube of a quarter of the
    // distance, clustered at the distance plus the cube's diagonal.
    const double cell = params.table_connect_m / 4;
    std::unordered_map<int64_t, int> representative_of_cell;
    Points representatives;
    std::vector<int> cell_of_inlier(inliers.indices.size());
    for (size_t k = 0; k < inliers.indices.size(); ++k) {
      const Eigen::Vector3f p = subset->points[static_cast<size_t>(inliers.indices[k])].getVector3fMap();
      const int64_t key = ((static_cast<int64_t>(std::floor(p.x() / cell)) + (1 << 20)) << 42) |
                          ((static_cast<int64_t>(std::floor(p.y() / cell)) + (1 << 20)) << 21) |
                          (static_cast<int64_t>(std::floor(p.z() / cell)) + (1 << 20));
      const auto [it, inserted] = representative_of_cell.emplace(key, static_cast<int>(representatives.size()));
      if (inserted) representatives.push_back(p);
      cell_of_inlier[k] = it->second;
    }
    const std::vector<std::vector<int>> parts =
        euclidean_clusters(representatives, params.table_connect_m + cell * std::sqrt(3.0));
    std::vector<int> part_of(representatives.size());
    for (size_t c = 0; c < parts.size(); ++c) {
      for (int r : parts[c]) part_of[static_cast<size_t>(r)] = static_cast<int>(c);
    }
    std::vector<size_t> size_of(parts.size(), 0);
    for (int r : cell_of_inlier) ++size_of[static_cast<size_t>(part_of[static_cast<size_t>(r)])];
    const int largest = static_cast<int>(std::max_element(size_of.begin(), size_of.end()) - size_of.begin());
    std::vector<int> table_indices;
    table_indices.reserve(size_of[static_cast<size_t>(largest)]);
    for (size_t k = 0; k < inliers.indices.size(); ++k) {
      if (part_of[static_cast<size_t>(cell_of_inlier[k])] == largest) table_indices.push_back(inliers.indices[k]);
    }
    inliers.indices = std::move(table_indices);
  }
  Vector3 mean = Vector3::Zero();
  for (int i : inliers.indices) mean += subset->points[static_cast<size_t>(i)].getVector3fMap().cast<double>();
  mean /= static_cast<double>(inliers.indices.size());
  table.origin = mean - table.plane.distance(mean) * table.plane.normal;
  table.u = table.plane.normal.unitOrthogonal();
  table.v = table.plane.normal.cross(table.u);
  constexpr int kDirections = 720;
  std::vector<Eigen::Vector2d> farthest(kDirections, Eigen::Vector2d::Zero());
  std::vector<double> farthest_r2(kDirections, -1.0);
  for (int i : inliers.indices) {
    const Vector3 q = subset->points[static_cast<size_t>(i)].getVector3fMap().cast<double>() - table.origin;
    const Eigen::Vector2d p(q.dot(table.u), q.dot(table.v));
    const int bin =
        std::min(kDirections - 1, static_cast<int>((std::atan2(p.y(), p.x()) + M_PI) / (2 * M_PI) * kDirections));
    if (p.squaredNorm() > farthest_r2[static_cast<size_t>(bin)]) {
      farthest_r2[static_cast<size_t>(bin)] = p.squaredNorm();
      farthest[static_cast<size_t>(bin)] = p;
    }
  }
  std::vector<Eigen::Vector2d> extremes;
  for (int b = 0; b < kDirections; ++b) {
    if (farthest_r2[static_cast<size_t>(b)] >= 0) extremes.push_back(farthest[static_cast<size_t>(b)]);
  }
  table.hull = convex_hull(std::move(extremes));
  result.plane_ms = ms_since(start);
  start = std::chrono::steady_clock::now();

  // 3. Every point: table inlier, object candidate (above, inside the outline), or neither.
  Points candidates;
  std::vector<int> candidate_index;
  Vector3 inlier_sum = Vector3::Zero();
  const Eigen::Vector3f n = table.plane.normal.cast<float>();
  const float d = static_cast<float>(table.plane.offset);
  const float threshold = static_cast<float>(params.plane_distance_m);
  const float min_h = static_cast<float>(params.min_height_m), max_h = static_cast<float>(params.max_height_m);
  for (size_t i = 0; i < cloud.size(); ++i) {
    const CloudPoint& p = cloud.points[i];
    if (!is_finite(p)) continue;
    const float h = n.x() * p.x + n.y() * p.y + n.z() * p.z + d;
    if (std::abs(h) <= threshold) {
      ++table.inlier_count;
      inlier_sum += Vector3(p.x, p.y, p.z);
    }
    if (h > min_h && h <= max_h && table.contains(Vector3(p.x, p.y, p.z))) {
      candidates.emplace_back(p.x, p.y, p.z);
      candidate_index.push_back(static_cast<int>(i));
    }
  }
  table.centroid = table.inlier_count ? Vector3(inlier_sum / static_cast<double>(table.inlier_count)) : mean;
  result.plane_found = true;
  result.object_points = candidates.size();
  result.points_ms = ms_since(start);
  start = std::chrono::steady_clock::now();

  // 4. Objects: Euclidean clusters of radius r_s; sizes are judged here so both ends are counted.
  for (const std::vector<int>& cluster : euclidean_clusters(candidates, params.cluster_tolerance_m)) {
    const size_t size = cluster.size();
    if (size < static_cast<size_t>(params.min_cluster_points)) {
      ++result.clusters_too_small;
    } else if (size > static_cast<size_t>(params.max_cluster_points)) {
      ++result.clusters_too_large;
    } else {
      std::vector<int> indices;
      indices.reserve(size);
      for (int i : cluster) indices.push_back(candidate_index[static_cast<size_t>(i)]);
      result.clusters.push_back(std::move(indices));
    }
  }
  std::stable_sort(result.clusters.begin(), result.clusters.end(),
                   [](const std::vector<int>& a, const std::vector<int>& b) { return a.size() > b.size(); });
  result.cluster_ms = ms_since(start);
  return result;
}

}  // namespace proxfusion::perception
