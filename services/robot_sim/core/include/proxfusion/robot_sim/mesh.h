#pragma once
// Triangle meshes of the simulated world, in an object's own frame (metres), with a bounding
// volume hierarchy for ray casting (the finger sensors cast a handful of rays per sample).
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "proxfusion/common/geometry.h"

namespace proxfusion::sim {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;  ///< counter-clockwise seen from outside
  /// Closed and wound outward: back faces can be culled. The generators set it; load_obj sets it
  /// when every edge is shared by exactly two triangles in opposite directions and the volume is
  /// positive.
  bool closed_outward = false;

  void append(const TriangleMesh& other);
  /// Axis-aligned bounds (min, max) of the vertices.
  std::pair<Eigen::Vector3f, Eigen::Vector3f> bounds() const;
  /// Outward unit normal of triangle t.
  Eigen::Vector3f normal(size_t t) const;
};

/// Reads the v and f records of a Wavefront OBJ (f entries may be "i", "i/t", "i//n", "i/t/n";
/// polygons are fanned into triangles). Throws std::runtime_error naming the file and line.
TriangleMesh load_obj(const std::string& path, double scale = 1.0);

/// Axis-aligned box with its bottom face centred on the origin (z from 0 to size.z).
TriangleMesh make_box(const Vector3& size);
/// Box centred on `center`, for building compound shapes.
TriangleMesh make_box_at(const Vector3& size, const Vector3& center);
/// Closed cylinder about +z, bottom at z = 0.
TriangleMesh make_cylinder(double radius, double height, int segments);
/// Open-topped box with walls of `wall` thickness, bottom at z = 0.
TriangleMesh make_basket(const Vector3& size, double wall);
/// Rectangle in the z = 0 plane facing +z, centred on the origin.
TriangleMesh make_quad(double size_x, double size_y);

struct RayHit {
  double distance = 0.0;   ///< along the (unit) ray direction, m
  Eigen::Vector3d normal;  ///< unit, facing the ray origin's side
  int triangle = -1;
};

/// Ray casting against one mesh, in the mesh's frame.
class MeshBvh {
 public:
  explicit MeshBvh(std::shared_ptr<const TriangleMesh> mesh);
  /// Nearest hit with distance in [0, max_distance], or nothing. Back faces count too (the
  /// sensors may start inside a compressed surface).
  std::optional<RayHit> cast(const Vector3& origin, const Vector3& direction, double max_distance) const;
  const TriangleMesh& mesh() const { return *mesh_; }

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

/// Moller-Trumbore; distance along `direction` (unit), or nothing.
std::optional<double> intersect_triangle(const Vector3& origin, const Vector3& direction, const Vector3& a,
                                         const Vector3& b, const Vector3& c);

}  // namespace proxfusion::sim
