#include "proxfusion/perception/cloud.h"

#include <cmath>
#include <limits>
#include <unordered_set>

namespace proxfusion::perception {

size_t count_finite(const Cloud& cloud) {
  size_t n = 0;
  for (const CloudPoint& p : cloud.points) n += is_finite(p) ? 1 : 0;
  return n;
}

Points gather(const Cloud& cloud, const std::vector<int>& indices) {
  Points out;
  out.reserve(indices.size());
  for (int i : indices) out.push_back(position(cloud.points[static_cast<size_t>(i)]));
  return out;
}

Cloud from_points(const Points& points, uint32_t rgb) {
  Cloud cloud;
  cloud.points.reserve(points.size());
  for (const Eigen::Vector3f& p : points) {
    if (!p.allFinite()) continue;
    cloud.points.push_back(CloudPoint{p.x(), p.y(), p.z(), rgb});
  }
  cloud.width = static_cast<uint32_t>(cloud.points.size());
  cloud.height = 1;
  return cloud;
}

PointStats point_stats(const Points& points, const Isometry3& X_OutCloud) {
  PointStats stats;
  if (points.empty()) return stats;
  stats.min = Vector3::Constant(std::numeric_limits<double>::infinity());
  stats.max = -stats.min;
  Vector3 sum = Vector3::Zero();
  for (const Eigen::Vector3f& p : points) {
    const Vector3 q = X_OutCloud * p.cast<double>();
    sum += q;
    stats.min = stats.min.cwiseMin(q);
    stats.max = stats.max.cwiseMax(q);
  }
  stats.count = points.size();
  stats.centroid = sum / static_cast<double>(points.size());
  return stats;
}

Points thin_to_grid(const Points& points, double cell) {
  struct KeyHash {
    size_t operator()(const Eigen::Vector3i& k) const {
      return static_cast<size_t>(k.x()) * 73856093u ^ static_cast<size_t>(k.y()) * 19349663u ^
             static_cast<size_t>(k.z()) * 83492791u;
    }
  };
  struct KeyEq {
    bool operator()(const Eigen::Vector3i& a, const Eigen::Vector3i& b) const { return a == b; }
  };
  std::unordered_set<Eigen::Vector3i, KeyHash, KeyEq> seen;
  seen.reserve(points.size());
  Points out;
  const double inv = 1.0 / cell;
  for (const Eigen::Vector3f& p : points) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3i key(static_cast<int>(std::floor(p.x() * inv)), static_cast<int>(std::floor(p.y() * inv)),
                              static_cast<int>(std::floor(p.z() * inv)));
    if (seen.insert(key).second) out.push_back(p);
  }
  return out;
}

}  // namespace proxfusion::perception
