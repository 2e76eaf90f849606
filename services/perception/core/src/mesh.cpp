// OBJ reading, box primitive and the z-buffer renderer of model views (no PCL).
#include "proxfusion/perception/mesh.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace proxfusion::perception {

TriangleMesh load_obj(const std::string& path, double scale) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open mesh '" + path + "'");
  TriangleMesh mesh;
  std::string line;
  int line_number = 0;
  const auto fail = [&](const std::string& why) {
    throw std::runtime_error(path + ":" + std::to_string(line_number) + ": " + why);
  };
  while (std::getline(in, line)) {
    ++line_number;
    if (line.size() < 2) continue;
    if (line[0] == 'v' && line[1] == ' ') {
      std::istringstream fields(line.substr(2));
      double x, y, z;
      if (!(fields >> x >> y >> z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
        fail("bad vertex");
      }
      mesh.vertices.emplace_back(static_cast<float>(x * scale), static_cast<float>(y * scale),
                                 static_cast<float>(z * scale));
    } else if (line[0] == 'f' && line[1] == ' ') {
      std::istringstream fields(line.substr(2));
      std::string token;
      std::vector<int> polygon;
      while (fields >> token) {
        // "i", "i/t", "i//n", "i/t/n"; negative indices count back from the last vertex.
        const long index = std::strtol(token.c_str(), nullptr, 10);
        const long resolved = index > 0 ? index - 1 : static_cast<long>(mesh.vertices.size()) + index;
        if (index == 0 || resolved < 0 || resolved >= static_cast<long>(mesh.vertices.size())) {
          fail("face index '" + token + "' out of range");
        }
        polygon.push_back(static_cast<int>(resolved));
      }
      if (polygon.size() < 3) fail("face with fewer than 3 vertices");
      for (size_t i = 1; i + 1 < polygon.size(); ++i) mesh.faces.emplace_back(polygon[0], polygon[i], polygon[i + 1]);
    }
  }
  if (mesh.faces.empty()) throw std::runtime_error("mesh '" + path + "' has no faces");
  return mesh;
}

TriangleMesh make_box(const Vector3& size) {
  TriangleMesh mesh;
  const float hx = static_cast<float>(size.x() / 2), hy = static_cast<float>(size.y() / 2);
  const float h = static_cast<float>(size.z());
  for (int i = 0; i < 8; ++i) {
    mesh.vertices.emplace_back((i & 1) ? hx : -hx, (i & 2) ? hy : -hy, (i & 4) ? h : 0.f);
  }
  // Two triangles per face, counter-clockwise from outside.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    mesh.faces.emplace_back(q[0], q[1], q[2]);
    mesh.faces.emplace_back(q[0], q[2], q[3]);
  }
  return mesh;
}

Isometry3 look_at(const Vector3& eye, const Vector3& target, const Vector3& up) {
  const Vector3 z = (target - eye).normalized();
  Vector3 x = z.cross(up);
  if (x.norm() < 1e-9) x = z.unitOrthogonal();  // looking along `up`
  x.normalize();
  const Vector3 y = z.cross(x);
  Isometry3 X = Isometry3::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = eye;
  return X;
}

Points render_visible_points(const TriangleMesh& mesh, const Isometry3& X_MeshCamera, const PinholeIntrinsics& camera) {
  const int w = camera.width, h = camera.height;
  std::vector<float> depth(static_cast<size_t>(w) * static_cast<size_t>(h), std::numeric_limits<float>::infinity());
  const Eigen::Isometry3f X_CameraMesh = X_MeshCamera.inverse().cast<float>();
  std::vector<Eigen::Vector3f> vertices(mesh.vertices.size());
  for (size_t i = 0; i < vertices.size(); ++i) vertices[i] = X_CameraMesh * mesh.vertices[i];
  const float fx = static_cast<float>(camera.fx), fy = static_cast<float>(camera.fy);
  const float cx = static_cast<float>(camera.cx), cy = static_cast<float>(camera.cy);
  constexpr float kNear = 0.01f;
  for (const Eigen::Vector3i& f : mesh.faces) {
    const Eigen::Vector3f& a = vertices[static_cast<size_t>(f[0])];
    const Eigen::Vector3f& b = vertices[static_cast<size_t>(f[1])];
    const Eigen::Vector3f& c = vertices[static_cast<size_t>(f[2])];
    if (a.z() < kNear || b.z() < kNear || c.z() < kNear) continue;  // models are rendered well in front
    const Eigen::Vector2f pa(fx * a.x() / a.z() + cx, fy * a.y() / a.z() + cy);
    const Eigen::Vector2f pb(fx * b.x() / b.z() + cx, fy * b.y() / b.z() + cy);
    const Eigen::Vector2f pc(fx * c.x() / c.z() + cx, fy * c.y() / c.z() + cy);
    const float area = (pb - pa).x() * (pc - pa).y() - (pb - pa).y() * (pc - pa).x();
    if (std::abs(area) < 1e-12f) continue;
    const int u0 = std::max(0, static_cast<int>(std::ceil(std::min({pa.x(), pb.x(), pc.x()}))));
    const int u1 = std::min(w - 1, static_cast<int>(std::floor(std::max({pa.x(), pb.x(), pc.x()}))));
    const int v0 = std::max(0, static_cast<int>(std::ceil(std::min({pa.y(), pb.y(), pc.y()}))));
    const int v1 = std::min(h - 1, static_cast<int>(std::floor(std::max({pa.y(), pb.y(), pc.y()}))));
    const Eigen::Vector3f normal = (b - a).cross(c - a);
    const float plane = normal.dot(a);
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        const Eigen::Vector2f p(static_cast<float>(u), static_cast<float>(v));
        // Edge functions, same sign as the area: inside (either winding; back faces hide too).
        const float e0 = ((pb - pa).x() * (p - pa).y() - (pb - pa).y() * (p - pa).x()) / area;
        const float e1 = ((pc - pb).x() * (p - pb).y() - (pc - pb).y() * (p - pb).x()) / area;
        const float e2 = ((pa - pc).x() * (p - pc).y() - (pa - pc).y() * (p - pc).x()) / area;
        if (e0 < 0 || e1 < 0 || e2 < 0) continue;
        // Depth where the pixel's ray meets the triangle's plane: exact under perspective.
        const Eigen::Vector3f ray((p.x() - cx) / fx, (p.y() - cy) / fy, 1.f);
        const float denominator = normal.dot(ray);
        if (std::abs(denominator) < 1e-12f) continue;
        const float z = plane / denominator;
        float& stored = depth[static_cast<size_t>(v) * static_cast<size_t>(w) + static_cast<size_t>(u)];
        if (z > kNear && z < stored) stored = z;
      }
    }
  }
  Points points;
  const Eigen::Isometry3f X_MC = X_MeshCamera.cast<float>();
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const float z = depth[static_cast<size_t>(v) * static_cast<size_t>(w) + static_cast<size_t>(u)];
      if (!std::isfinite(z)) continue;
      const Eigen::Vector3f p_C((static_cast<float>(u) - cx) / fx * z, (static_cast<float>(v) - cy) / fy * z, z);
      points.push_back(X_MC * p_C);
    }
  }
  return points;
}

}  // namespace proxfusion::perception
