#include "proxfusion/mesh/depth_render.h"

namespace proxfusion::mesh {

void ZBuffer::reset(const PinholeCamera& camera, float near) {
  width_ = camera.width;
  height_ = camera.height;
  fx_ = static_cast<float>(camera.fx);
  fy_ = static_cast<float>(camera.fy);
  cx_ = static_cast<float>(camera.cx);
  cy_ = static_cast<float>(camera.cy);
  near_ = near;
  inv_depth_.assign(static_cast<size_t>(std::max(width_, 0)) * static_cast<size_t>(std::max(height_, 0)), 0.0f);
}

namespace {

void draw_mesh(const TriangleMesh& mesh, const Isometry3& X_MeshCamera, ZBuffer* zbuffer) {
  const Eigen::Isometry3f X_CameraMesh = X_MeshCamera.inverse().cast<float>();
  std::vector<Eigen::Vector3f> vertices(mesh.vertices.size());
  for (size_t i = 0; i < vertices.size(); ++i) vertices[i] = X_CameraMesh * mesh.vertices[i];
  // Both windings are drawn: back faces hide what is behind them too (open or inward meshes).
  for (const Eigen::Vector3i& t : mesh.triangles) {
    zbuffer->draw(vertices[static_cast<size_t>(t[0])], vertices[static_cast<size_t>(t[1])],
                  vertices[static_cast<size_t>(t[2])], [](size_t) {});
  }
}

}  // namespace

std::vector<float> render_depth(const TriangleMesh& mesh, const Isometry3& X_MeshCamera, const PinholeCamera& camera) {
  ZBuffer zbuffer;
  zbuffer.reset(camera);
  draw_mesh(mesh, X_MeshCamera, &zbuffer);
  std::vector<float> depth(zbuffer.size());
  for (size_t p = 0; p < depth.size(); ++p) depth[p] = zbuffer.depth(p);
  return depth;
}

std::vector<Eigen::Vector3f> render_visible_points(const TriangleMesh& mesh, const Isometry3& X_MeshCamera,
                                                   const PinholeCamera& camera) {
  ZBuffer zbuffer;
  zbuffer.reset(camera);
  draw_mesh(mesh, X_MeshCamera, &zbuffer);
  const float fx = static_cast<float>(camera.fx), fy = static_cast<float>(camera.fy);
  const float cx = static_cast<float>(camera.cx), cy = static_cast<float>(camera.cy);
  const Eigen::Isometry3f X_MC = X_MeshCamera.cast<float>();
  std::vector<Eigen::Vector3f> points;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const float z =
          zbuffer.depth(static_cast<size_t>(v) * static_cast<size_t>(camera.width) + static_cast<size_t>(u));
      if (!(z > 0.0f)) continue;
      const Eigen::Vector3f p_C((static_cast<float>(u) - cx) / fx * z, (static_cast<float>(v) - cy) / fy * z, z);
      points.push_back(X_MC * p_C);
    }
  }
  return points;
}

}  // namespace proxfusion::mesh
