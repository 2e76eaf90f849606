#pragma once
// Triangle meshes, shared by the simulator (its world) and perception (its model library): the
// mesh type, the Wavefront OBJ reader, primitive shapes, rigid transforms and area-weighted
// surface sampling. Eigen and std only. Metres, in the mesh's own frame unless stated.
#include <Eigen/Core>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "proxfusion/common/geometry.h"

namespace proxfusion::mesh {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;   ///< m
  std::vector<Eigen::Vector3i> triangles;  ///< vertex indices, counter-clockwise seen from outside
  /// Closed and wound outward: back faces can be culled. The generators set it; load_obj sets it
  /// when every edge is shared by exactly two triangles in opposite directions and the volume is
  /// positive.
  bool closed_outward = false;

  /// Appends `other`'s vertices and triangles (closed_outward is left to the caller).
  void append(const TriangleMesh& other);
  /// Axis-aligned bounds (min, max) of the vertices.
  std::pair<Eigen::Vector3f, Eigen::Vector3f> bounds() const;
  /// Outward unit normal of triangle t (+z for a degenerate triangle).
  Eigen::Vector3f normal(size_t t) const;
  /// Area of triangle t, m^2.
  double area(size_t t) const;
};

/// Reads the `v` and `f` records of a Wavefront OBJ (f entries may be "i", "i/t", "i//n", "i/t/n",
/// negative indices count back from the last vertex; polygons are fanned into triangles; other
/// records are ignored); vertices are multiplied by `scale`. Throws std::runtime_error naming the
/// file and, for a bad record, the line ("path:line: why").
TriangleMesh load_obj(const std::string& path, double scale = 1.0);

/// Axis-aligned box of `size` with its bottom face centred on the origin (z from 0 to size.z, like
/// the YCB meshes).
TriangleMesh make_box(const Vector3& size);
/// Axis-aligned box centred on `center`, for building compound shapes.
TriangleMesh make_box_at(const Vector3& size, const Vector3& center);
/// Closed cylinder about +z, bottom at z = 0.
TriangleMesh make_cylinder(double radius, double height, int segments);
/// Open-topped box with walls of `wall` thickness, bottom at z = 0.
TriangleMesh make_basket(const Vector3& size, double wall);
/// Rectangle in the z = 0 plane facing +z, centred on the origin (not closed).
TriangleMesh make_quad(double size_x, double size_y);

/// The mesh with every vertex mapped through X_AM (mesh frame M -> frame A). A reflection flips
/// the winding, so closed_outward is kept only for proper rotations.
TriangleMesh transformed(const TriangleMesh& mesh, const Isometry3& X_AM);

/// A point on the surface with the outward normal of its triangle.
struct SurfacePoint {
  Eigen::Vector3f position;
  Eigen::Vector3f normal;
};
/// `count` points drawn uniformly over the surface: a triangle in proportion to its area, a point
/// uniformly within it. Empty when the mesh has no area.
std::vector<SurfacePoint> sample_surface(const TriangleMesh& mesh, size_t count, std::mt19937_64& rng);

}  // namespace proxfusion::mesh
