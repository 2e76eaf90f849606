#include "proxfusion/robot_sim/mesh.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace proxfusion::sim {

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
  while (std::getline(in, line)) {
    ++line_number;
    std::istringstream fields(line);
    std::string tag;
    fields >> tag;
    if (tag == "v") {
      double x, y, z;
      if (!(fields >> x >> y >> z)) throw std::runtime_error(path + ":" + std::to_string(line_number) + ": bad vertex");
      mesh.vertices.emplace_back(static_cast<float>(x * scale), static_cast<float>(y * scale),
                                 static_cast<float>(z * scale));
    } else if (tag == "f") {
      std::vector<int> corners;
      std::string corner;
      while (fields >> corner) {
        const int index = std::atoi(corner.substr(0, corner.find('/')).c_str());
        const int resolved = index < 0 ? static_cast<int>(mesh.vertices.size()) + index : index - 1;
        if (resolved < 0 || resolved >= static_cast<int>(mesh.vertices.size())) {
          throw std::runtime_error(path + ":" + std::to_string(line_number) + ": face refers to vertex " +
                                   corner.substr(0, corner.find('/')) + ", which is not defined");
        }
        corners.push_back(resolved);
      }
      if (corners.size() < 3)
        throw std::runtime_error(path + ":" + std::to_string(line_number) + ": face with fewer than 3 corners");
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

std::optional<double> intersect_triangle(const Vector3& origin, const Vector3& direction, const Vector3& a,
                                         const Vector3& b, const Vector3& c) {
  const Vector3 e1 = b - a, e2 = c - a;
  const Vector3 p = direction.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-14) return std::nullopt;
  const double inv = 1.0 / det;
  const Vector3 s = origin - a;
  const double u = s.dot(p) * inv;
  if (u < 0.0 || u > 1.0) return std::nullopt;
  const Vector3 q = s.cross(e1);
  const double v = direction.dot(q) * inv;
  if (v < 0.0 || u + v > 1.0) return std::nullopt;
  const double t = e2.dot(q) * inv;
  if (t < 0.0) return std::nullopt;
  return t;
}

MeshBvh::MeshBvh(std::shared_ptr<const TriangleMesh> mesh) : mesh_(std::move(mesh)) {
  const auto& m = *mesh_;
  order_.resize(m.triangles.size());
  std::iota(order_.begin(), order_.end(), 0);
  triangle_boxes_.reserve(m.triangles.size());
  for (const auto& t : m.triangles) {
    Eigen::AlignedBox3f box(m.vertices[t[0]]);
    box.extend(m.vertices[t[1]]);
    box.extend(m.vertices[t[2]]);
    triangle_boxes_.push_back(box);
  }
  nodes_.reserve(2 * m.triangles.size() / 4 + 1);
  if (!order_.empty()) build(0, static_cast<int>(order_.size()), 0);
}

int MeshBvh::build(int first, int count, int depth) {
  Node node;
  node.box.setEmpty();
  for (int i = first; i < first + count; ++i) node.box.extend(triangle_boxes_[order_[i]]);
  const int index = static_cast<int>(nodes_.size());
  nodes_.push_back(node);
  if (count <= 4 || depth > 40) {
    nodes_[index].first = first;
    nodes_[index].count = count;
    return index;
  }
  // Split at the median of the centroids along the longest axis.
  int axis;
  node.box.sizes().maxCoeff(&axis);
  const int middle = first + count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + middle, order_.begin() + first + count,
                   [&](int a, int b) { return triangle_boxes_[a].center()[axis] < triangle_boxes_[b].center()[axis]; });
  const int left = build(first, middle - first, depth + 1);
  const int right = build(middle, first + count - middle, depth + 1);
  nodes_[index].left = left;
  nodes_[index].right = right;
  return index;
}

namespace {
// Slab test; returns the entry distance or nothing.
std::optional<double> hit_box(const Eigen::AlignedBox3f& box, const Vector3& origin, const Vector3& inv_dir,
                              double max_distance) {
  double t0 = 0.0, t1 = max_distance;
  for (int k = 0; k < 3; ++k) {
    double near = (box.min()[k] - origin[k]) * inv_dir[k];
    double far = (box.max()[k] - origin[k]) * inv_dir[k];
    if (near > far) std::swap(near, far);
    t0 = std::max(t0, near);
    t1 = std::min(t1, far);
    if (t0 > t1) return std::nullopt;
  }
  return t0;
}
}  // namespace

std::optional<RayHit> MeshBvh::cast(const Vector3& origin, const Vector3& direction, double max_distance) const {
  if (nodes_.empty()) return std::nullopt;
  const Vector3 inv_dir(1.0 / direction.x(), 1.0 / direction.y(), 1.0 / direction.z());
  std::optional<RayHit> best;
  double best_t = max_distance;
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  const auto& m = *mesh_;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (!hit_box(node.box, origin, inv_dir, best_t)) continue;
    if (node.left < 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        const auto& tri = m.triangles[order_[i]];
        const auto t = intersect_triangle(origin, direction, m.vertices[tri[0]].cast<double>(),
                                          m.vertices[tri[1]].cast<double>(), m.vertices[tri[2]].cast<double>());
        if (t && *t <= best_t) {
          best_t = *t;
          RayHit hit;
          hit.distance = *t;
          hit.triangle = order_[i];
          Vector3 n = m.normal(order_[i]).cast<double>();
          if (n.dot(direction) > 0) n = -n;
          hit.normal = n;
          best = hit;
        }
      }
    } else if (top + 2 <= 128) {
      stack[top++] = node.left;
      stack[top++] = node.right;
    }
  }
  return best;
}

}  // namespace proxfusion::sim
