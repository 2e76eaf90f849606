// Plane, table outline and 2-D convex hull (no PCL).
#include <algorithm>

#include "proxfusion/perception/segmentation.h"

namespace proxfusion::perception {

Plane Plane::transformed(const Isometry3& X_BA) const {
  Plane out;
  out.normal = X_BA.linear() * normal;
  // A point p_A on the plane maps to X_BA p_A; n_B . p_B + d_B = n_A . p_A + d_A.
  out.offset = offset - out.normal.dot(X_BA.translation());
  return out;
}

bool Table::contains(const Vector3& p) const {
  const Vector3 q = p - origin;
  return inside_convex(hull, Eigen::Vector2d(q.dot(u), q.dot(v)));
}

namespace {
double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}
}  // namespace

std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> points) {
  std::sort(points.begin(), points.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  std::vector<Eigen::Vector2d> hull(2 * points.size());
  size_t k = 0;
  for (size_t i = 0; i < points.size(); ++i) {  // lower chain
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (size_t i = points.size() - 1, t = k + 1; i-- > 0;) {  // upper chain
    while (k >= t && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

bool inside_convex(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& p) {
  const size_t n = hull.size();
  if (n < 3) return false;
  // Fan from vertex 0: p must lie within the wedge (h1, h_{n-1}), then inside its triangle.
  if (cross(hull[0], hull[1], p) < 0 || cross(hull[0], hull[n - 1], p) > 0) return false;
  size_t lo = 1, hi = n - 1;  // p is between rays 0->lo and 0->hi
  while (hi - lo > 1) {
    const size_t mid = (lo + hi) / 2;
    if (cross(hull[0], hull[mid], p) >= 0) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return cross(hull[lo], hull[hi], p) >= 0;
}

}  // namespace proxfusion::perception
