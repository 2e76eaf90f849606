#pragma once
// Triangle meshes for the model library: an OBJ reader, a box primitive and a pinhole z-buffer
// renderer that returns the surface points a camera sees (one per pixel), so that models are
// described the way the camera will see them (partial views), not as closed surfaces.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "proxfusion/perception/cloud.h"

namespace proxfusion::perception {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;  ///< m
  std::vector<Eigen::Vector3i> faces;     ///< vertex indices, counter-clockwise seen from outside
};

/// Reads the `v` and `f` lines of a Wavefront OBJ (polygons are fanned into triangles; texture and
/// normal indices ignored); vertices are multiplied by `scale`. Throws std::runtime_error naming the
/// file and line on bad input.
TriangleMesh load_obj(const std::string& path, double scale = 1.0);
/// A box of `size` (m), bottom face at z = 0, centred in x and y (like the YCB meshes).
TriangleMesh make_box(const Vector3& size);

/// Pinhole intrinsics in pixels.
struct PinholeIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 570.3, fy = 570.3;
  double cx = 319.5, cy = 239.5;
};

/// The camera's optical frame (z forward, x right, y down) at `eye` looking at `target`, with
/// image "up" towards `up`: X_WorldCamera.
Isometry3 look_at(const Vector3& eye, const Vector3& target, const Vector3& up = Vector3::UnitZ());

/// Surface points of `mesh` visible from a camera at X_MeshCamera (one per covered pixel, the
/// nearest surface), in the mesh frame.
Points render_visible_points(const TriangleMesh& mesh, const Isometry3& X_MeshCamera, const PinholeIntrinsics& camera);

}  // namespace proxfusion::perception
