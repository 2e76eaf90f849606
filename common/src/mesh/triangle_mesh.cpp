#include "proxfusion/mesh/triangle_mesh.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

namespace proxfusion::mesh {

void TriangleMesh::append(const TriangleMesh& other) {
  const int offset = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  for (const auto& t : other.triangles) triangles.emplace_back(t + Eigen::Vector3i::Constant(offset));
}

std::pair<Eigen::Vector3f, Eigen::Vector3f> TriangleMesh::bounds() const {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (const auto& v : vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  return {lo, hi};
}

Eigen::Vector3f TriangleMesh::normal(size_t t) const {
  const auto& tri = triangles[t];
  const Eigen::Vector3f n = (vertices[tri[1]] - vertices[tri[0]]).cross(vertices[tri[2]] - vertices[tri[0]]);
  const float norm = n.norm();
  return norm > 0 ? Eigen::Vector3f(n / norm) : Eigen::Vector3f::UnitZ();
}

double TriangleMesh::area(size_t t) const {
  const auto& tri = triangles[t];
  const Vector3 a = vertices[tri[0]].cast<double>();
  return 0.5 * (vertices[tri[1]].cast<double>() - a).cross(vertices[tri[2]].cast<double>() - a).norm();
}

namespace {

bool is_closed_outward(const TriangleMesh& mesh) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : mesh.triangles) {
    for (int e = 0; e < 3; ++e) {
      if (++directed[{t[e], t[(e + 1) % 3]}] > 1) return false;  // an edge twice in one direction
    }
  }
  for (const auto& [edge, count] : directed) {
    if (!directed.count({edge.second, edge.first})) return false;  // a border: not closed
  }
  double volume = 0.0;
  for (const auto& t : mesh.triangles) {
    volume += mesh.vertices[t[0]].cast<double>().dot(
        mesh.vertices[t[1]].cast<double>().cross(mesh.vertices[t[2]].cast<double>()));
  }
  return volume > 0.0;
}

}  // namespace

TriangleMesh load_obj(const std::string& path, double scale) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open mesh");
  TriangleMesh mesh;
  std::string line;
  int line_number = 0;
  const auto fail = [&](const std::string& why) {
    throw std::runtime_error(path + ":" + std::to_string(line_number) + ": " + why);
  };
  while (std::getline(in, line)) {
    ++line_number;
    std::istringstream fields(line);
    std::string tag;
    fields >> tag;
    if (tag == "v") {
      double x, y, z;
      if (!(fields >> x >> y >> z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) fail("bad vertex");
      const Eigen::Vector3f v(static_cast<float>(x * scale), static_cast<float>(y * scale),
                              static_cast<float>(z * scale));
      // A huge scale makes infinite corners, and the BVH's median split then compares NaN centres.
      if (!v.allFinite()) fail("vertex out of range once scaled by " + std::to_string(scale));
      mesh.vertices.push_back(v);
    } else if (tag == "f") {
      std::vector<int> corners;
      std::string corner;
      while (fields >> corner) {
        // The vertex index is the part before the first '/'.
        const std::string index_text = corner.substr(0, corner.find('/'));
        const long index = std::strtol(index_text.c_str(), nullptr, 10);
        const long count = static_cast<long>(mesh.vertices.size());
        const long resolved = index < 0 ? count + index : index - 1;
        if (index == 0 || resolved < 0 || resolved >= count) {
          fail("face refers to vertex " + index_text + ", which is not defined");
        }
        corners.push_back(static_cast<int>(resolved));
      }
      if (corners.size() < 3) fail("face with fewer than 3 corners");
      for (size_t k = 1; k + 1 < corners.size(); ++k)
        mesh.triangles.emplace_back(corners[0], corners[k], corners[k + 1]);
    }
  }
  if (mesh.triangles.empty()) throw std::runtime_error(path + ": mesh has no faces");
  mesh.closed_outward = is_closed_outward(mesh);
  return mesh;
}

TriangleMesh make_box_at(const Vector3& size, const Vector3& center) {
  TriangleMesh mesh;
  const Vector3 h = 0.5 * size;
  for (int k = 0; k < 8; ++k) {
    const Vector3 corner(center.x() + ((k & 1) ? h.x() : -h.x()), center.y() + ((k & 2) ? h.y() : -h.y()),
                         center.z() + ((k & 4) ? h.z() : -h.z()));
    mesh.vertices.push_back(corner.cast<float>());
  }
  // Faces as quads of corner indices, counter-clockwise from outside.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    mesh.triangles.emplace_back(q[0], q[1], q[2]);
    mesh.triangles.emplace_back(q[0], q[2], q[3]);
  }
  mesh.closed_outward = true;
  return mesh;
}

TriangleMesh make_box(const Vector3& size) { return make_box_at(size, Vector3(0, 0, 0.5 * size.z())); }

TriangleMesh make_cylinder(double radius, double height, int segments) {
  TriangleMesh mesh;
  const int n = std::max(segments, 3);
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * M_PI * k / n;
    mesh.vertices.emplace_back(static_cast<float>(radius * std::cos(a)), static_cast<float>(radius * std::sin(a)), 0.f);
    mesh.vertices.emplace_back(static_cast<float>(radius * std::cos(a)), static_cast<float>(radius * std::sin(a)),
                               static_cast<float>(height));
  }
  const int bottom = static_cast<int>(mesh.vertices.size());
  mesh.vertices.emplace_back(0.f, 0.f, 0.f);
  mesh.vertices.emplace_back(0.f, 0.f, static_cast<float>(height));
  const int top = bottom + 1;
  for (int k = 0; k < n; ++k) {
    const int a0 = 2 * k, a1 = 2 * k + 1, b0 = 2 * ((k + 1) % n), b1 = b0 + 1;
    mesh.triangles.emplace_back(a0, b0, b1);
    mesh.triangles.emplace_back(a0, b1, a1);
    mesh.triangles.emplace_back(bottom, b0, a0);
    mesh.triangles.emplace_back(top, a1, b1);
  }
  mesh.closed_outward = true;
  return mesh;
}

TriangleMesh make_basket(const Vector3& size, double wall) {
  TriangleMesh mesh = make_box_at(Vector3(size.x(), size.y(), wall), Vector3(0, 0, 0.5 * wall));
  const double zc = 0.5 * size.z();
  mesh.append(make_box_at(Vector3(wall, size.y(), size.z()), Vector3(0.5 * (size.x() - wall), 0, zc)));
  mesh.append(make_box_at(Vector3(wall, size.y(), size.z()), Vector3(-0.5 * (size.x() - wall), 0, zc)));
  mesh.append(make_box_at(Vector3(size.x() - 2 * wall, wall, size.z()), Vector3(0, 0.5 * (size.y() - wall), zc)));
  mesh.append(make_box_at(Vector3(size.x() - 2 * wall, wall, size.z()), Vector3(0, -0.5 * (size.y() - wall), zc)));
  mesh.closed_outward = true;  // a union of closed boxes
  return mesh;
}

TriangleMesh make_quad(double size_x, double size_y) {
  TriangleMesh mesh;
  const float hx = static_cast<float>(0.5 * size_x), hy = static_cast<float>(0.5 * size_y);
  mesh.vertices = {{-hx, -hy, 0.f}, {hx, -hy, 0.f}, {hx, hy, 0.f}, {-hx, hy, 0.f}};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  return mesh;
}

TriangleMesh transformed(const TriangleMesh& mesh, const Isometry3& X_AM) {
  TriangleMesh out = mesh;
  const Eigen::Isometry3f X = X_AM.cast<float>();
  for (Eigen::Vector3f& v : out.vertices) v = X * v;
  out.closed_outward = mesh.closed_outward && X_AM.linear().determinant() > 0.0;
  return out;
}

std::vector<SurfacePoint> sample_surface(const TriangleMesh& mesh, size_t count, std::mt19937_64& rng) {
  std::vector<double> cumulative(mesh.triangles.size());
  double total = 0.0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) cumulative[t] = total += mesh.area(t);
  std::vector<SurfacePoint> points;
  if (!(total > 0.0)) return points;
  points.reserve(count);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (size_t k = 0; k < count; ++k) {
    const double pick = unit(rng) * total;
    const size_t t =
        std::min(static_cast<size_t>(std::upper_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin()),
                 cumulative.size() - 1);
    // Uniform in the triangle: fold the unit square's upper half back onto the lower one.
    double u = unit(rng), v = unit(rng);
    if (u + v > 1.0) {
      u = 1.0 - u;
      v = 1.0 - v;
    }
    const auto& tri = mesh.triangles[t];
    const Vector3 a = mesh.vertices[tri[0]].cast<double>();
    const Vector3 p =
        a + u * (mesh.vertices[tri[1]].cast<double>() - a) + v * (mesh.vertices[tri[2]].cast<double>() - a);
    points.push_back({p.cast<float>(), mesh.normal(t)});
  }
  return points;
}

}  // namespace proxfusion::mesh
