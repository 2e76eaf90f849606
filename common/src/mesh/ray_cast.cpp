#include "proxfusion/mesh/ray_cast.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace proxfusion::mesh {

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

Eigen::AlignedBox3f MeshBvh::bounds() const {
  if (nodes_.empty()) return Eigen::AlignedBox3f();
  return nodes_.front().box;
}

std::optional<RayHit> MeshBvh::cast(const Vector3& origin, const Vector3& direction, double max_distance,
                                    double min_distance) const {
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
        if (t && *t >= min_distance && *t <= best_t) {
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

}  // namespace proxfusion::mesh
