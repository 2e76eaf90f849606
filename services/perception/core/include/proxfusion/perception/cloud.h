#pragma once
// Point clouds as the perception core sees them: plain arrays, no PCL and no DDS type, so that
// every header of the service stays cheap to include. PCL lives in a few .cpp files only.
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <vector>

#include "proxfusion/common/geometry.h"

namespace proxfusion::perception {

/// One point: metres in the cloud's frame, colour packed 0x00RRGGBB as PCL packs "rgb".
/// A pixel without depth has NaN coordinates.
struct CloudPoint {
  float x = 0.f, y = 0.f, z = 0.f;
  uint32_t rgb = 0;
};
static_assert(sizeof(CloudPoint) == 16, "CloudPoint mirrors the 16-byte XYZRGB point of the wire");

struct Cloud {
  uint32_t width = 0;              ///< points per row
  uint32_t height = 0;             ///< rows; 1 = unorganized
  std::vector<CloudPoint> points;  ///< row-major, width * height
  bool organized() const { return height > 1; }
  size_t size() const { return points.size(); }
};

inline bool is_finite(const CloudPoint& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }
inline Eigen::Vector3f position(const CloudPoint& p) { return {p.x, p.y, p.z}; }

using Points = std::vector<Eigen::Vector3f>;

size_t count_finite(const Cloud& cloud);
/// The points at `indices` (which must be finite).
Points gather(const Cloud& cloud, const std::vector<int>& indices);
/// Unorganized cloud of finite points.
Cloud from_points(const Points& points, uint32_t rgb = 0);

/// Centroid (mean) and axis-aligned bounds of points mapped through X_OutCloud.
struct PointStats {
  Vector3 centroid = Vector3::Zero();
  Vector3 min = Vector3::Zero();
  Vector3 max = Vector3::Zero();
  size_t count = 0;
  Vector3 extent() const { return max - min; }
};
PointStats point_stats(const Points& points, const Isometry3& X_OutCloud = Isometry3::Identity());

/// Keeps the first point of every occupied cube of side `cell` (m), in input order.
Points thin_to_grid(const Points& points, double cell);

}  // namespace proxfusion::perception
