#pragma once
// Table segmentation (paper §IV.A): the dominant plane by RANSAC, removed; the points above it
// and inside the table's outline grouped into objects by Euclidean distance (radius r_s).
// Works on organized and unorganized clouds with NaNs. No PCL type in this header.
#include <string>
#include <vector>

#include "proxfusion/perception/cloud.h"

namespace proxfusion::perception {

struct SegmentationParams {
  double plane_distance_m = 0.01;  ///< RANSAC inlier distance
  int plane_max_iterations = 200;
  int plane_stride = 3;                ///< plane fitted on every stride-th row/column (stride^2-th point)
  int min_plane_inliers = 500;         ///< in the strided subset
  double table_connect_m = 0.05;       ///< the table: largest part of the inliers connected at this distance
  double min_height_m = 0.006;         ///< object points: this far above the plane...
  double max_height_m = 0.5;           ///< ...and at most this far
  double cluster_tolerance_m = 0.012;  ///< r_s
  int min_cluster_points = 40;
  int max_cluster_points = 60000;
  /// The sensor's position in the cloud's frame: the plane normal is turned towards it, so "above
  /// the table" is the sensor's side.
  Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();
};

/// A plane n . p + offset = 0 with a unit normal.
struct Plane {
  Vector3 normal = Vector3::UnitZ();
  double offset = 0.0;
  double distance(const Vector3& p) const { return normal.dot(p) + offset; }
  /// The same plane expressed in frame B, given X_BA (this plane is in A).
  Plane transformed(const Isometry3& X_BA) const;
};

struct Table {
  Plane plane;
  size_t inlier_count = 0;             ///< finite points of the whole cloud within plane_distance_m
  Vector3 centroid = Vector3::Zero();  ///< of those inliers
  /// Outline: convex hull of the inliers, in plane coordinates (u, v) about `origin`.
  Vector3 origin = Vector3::Zero(), u = Vector3::UnitX(), v = Vector3::UnitY();
  std::vector<Eigen::Vector2d> hull;
  bool contains(const Vector3& p) const;  ///< p projected onto the plane lies inside the outline
};

struct SegmentationResult {
  bool plane_found = false;
  std::string failure;  ///< why not, when !plane_found
  Table table;
  std::vector<std::vector<int>> clusters;  ///< indices into the cloud, largest first
  size_t finite_points = 0;
  size_t object_points = 0;  ///< above the table, inside its outline
  size_t clusters_too_small = 0;
  size_t clusters_too_large = 0;
  double plane_ms = 0, points_ms = 0, cluster_ms = 0;  ///< where the time went
};

SegmentationResult segment(const Cloud& cloud, const SegmentationParams& params);

/// Euclidean clusters (single linkage at `radius`: two points closer than it share a cluster) of
/// `points`, as index lists (in no particular order). Exact, O(n) expected: points are hashed into cubes of
/// radius/sqrt(3), so one cube is always one cluster, and neighbouring cubes join when any pair is close enough.
std::vector<std::vector<int>> euclidean_clusters(const Points& points, double radius);

/// Convex hull (counter-clockwise, no collinear points) of 2-D points (Andrew's monotone chain).
std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> points);
/// Point inside a counter-clockwise convex polygon (boundary included).
bool inside_convex(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& p);

}  // namespace proxfusion::perception
