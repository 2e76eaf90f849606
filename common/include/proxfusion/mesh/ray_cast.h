#pragma once
// Ray casting against a triangle mesh through a bounding volume hierarchy (median split on the
// longest axis), in the mesh's frame. The simulator's finger sensors cast a handful of rays per
// sample; tests ray-cast whole synthetic scenes with it.
#include <memory>
#include <optional>
#include <vector>

#include "proxfusion/mesh/triangle_mesh.h"

namespace proxfusion::mesh {

struct RayHit {
  double distance = 0.0;   ///< along the (unit) ray direction, m
  Eigen::Vector3d normal;  ///< unit, facing the ray origin's side
  int triangle = -1;
};

class MeshBvh {
 public:
  explicit MeshBvh(std::shared_ptr<const TriangleMesh> mesh);
  /// Nearest hit with distance in [min_distance, max_distance], or nothing. Back faces count too
  /// (the sensors may start inside a compressed surface).
  std::optional<RayHit> cast(const Vector3& origin, const Vector3& direction, double max_distance,
                             double min_distance = 0.0) const;
  const TriangleMesh& mesh() const { return *mesh_; }
  /// Bounds of the whole mesh (empty for a mesh without triangles).
  Eigen::AlignedBox3f bounds() const;

 private:
  struct Node {
    Eigen::AlignedBox3f box;
    int left = -1, right = -1;  // children; -1 for leaves
    int first = 0, count = 0;   // leaf triangle range in order_
  };
  int build(int first, int count, int depth);
  std::shared_ptr<const TriangleMesh> mesh_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
  std::vector<Eigen::AlignedBox3f> triangle_boxes_;
};

/// Moller-Trumbore; distance along `direction` (unit), t >= 0, or nothing.
std::optional<double> intersect_triangle(const Vector3& origin, const Vector3& direction, const Vector3& a,
                                         const Vector3& b, const Vector3& c);

}  // namespace proxfusion::mesh
