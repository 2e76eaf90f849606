#pragma once
// Distance from points to a triangle mesh's surface, for measuring a cloud against a true mesh
// (the merged 360° cloud of Table II against the mug). Exact point-to-triangle distances; the
// triangles are bucketed in a uniform grid so a query visits only the cells near the point.
// Metres, in the mesh's frame.
#include <Eigen/Core>
#include <limits>
#include <unordered_map>
#include <vector>

#include "proxfusion/mesh/triangle_mesh.h"

namespace proxfusion::mesh {

/// Squared distance from p to triangle (a, b, c) and the closest point on it (Ericson's regions).
double squared_distance_to_triangle(const Vector3& p, const Vector3& a, const Vector3& b, const Vector3& c,
                                    Vector3* closest = nullptr);

class SurfaceDistance {
 public:
  /// `cell` (m): grid spacing; about the size of the mesh's larger triangles works well.
  explicit SurfaceDistance(const TriangleMesh& mesh, double cell = 0.01);
  /// Distance (m) from p to the nearest point of the surface; +inf for an empty mesh.
  double distance(const Vector3& p) const;

 private:
  using Key = long long;
  Key key(int i, int j, int k) const;
  Eigen::Vector3i cell_of(const Vector3& p) const;

  std::vector<Vector3> vertices_;
  std::vector<Eigen::Vector3i> triangles_;
  double cell_;
  Vector3 origin_ = Vector3::Zero();
  Eigen::Vector3i cells_ = Eigen::Vector3i::Zero();  // grid size in cells along x, y, z
  std::unordered_map<Key, std::vector<int>> buckets_;
};

}  // namespace proxfusion::mesh
