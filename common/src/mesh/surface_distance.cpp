#include "proxfusion/mesh/surface_distance.h"

#include <algorithm>
#include <cmath>

namespace proxfusion::mesh {

double squared_distance_to_triangle(const Vector3& p, const Vector3& a, const Vector3& b, const Vector3& c,
                                    Vector3* closest) {
  // The closest point lies in one of seven Voronoi regions of the triangle: a vertex, an edge or
  // the face; barycentric tests pick it without a square root.
  const Vector3 ab = b - a, ac = c - a, ap = p - a;
  Vector3 q;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  const Vector3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  const Vector3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  const double vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
  if (d1 <= 0 && d2 <= 0) {
    q = a;
  } else if (d3 >= 0 && d4 <= d3) {
    q = b;
  } else if (d6 >= 0 && d5 <= d6) {
    q = c;
  } else if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    q = a + ab * (d1 / (d1 - d3));
  } else if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    q = a + ac * (d2 / (d2 - d6));
  } else if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    q = b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  } else {
    const double sum = va + vb + vc;
    if (std::abs(sum) < 1e-300) {
      q = a;  // a degenerate triangle: its first vertex
    } else {
      q = a + ab * (vb / sum) + ac * (vc / sum);
    }
  }
  if (closest) *closest = q;
  return (p - q).squaredNorm();
}

SurfaceDistance::SurfaceDistance(const TriangleMesh& mesh, double cell) : cell_(cell) {
  vertices_.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) vertices_.push_back(v.cast<double>());
  triangles_ = mesh.triangles;
  if (vertices_.empty() || triangles_.empty()) return;
  Vector3 lo = vertices_[0], hi = vertices_[0];
  for (const auto& v : vertices_) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  origin_ = lo;
  cells_ = ((hi - lo) / cell_).array().floor().cast<int>().matrix() + Eigen::Vector3i::Ones();
  for (size_t t = 0; t < triangles_.size(); ++t) {
    const auto& tri = triangles_[t];
    Vector3 tlo = vertices_[static_cast<size_t>(tri[0])], thi = tlo;
    for (int k = 1; k < 3; ++k) {
      tlo = tlo.cwiseMin(vertices_[static_cast<size_t>(tri[k])]);
      thi = thi.cwiseMax(vertices_[static_cast<size_t>(tri[k])]);
    }
    const Eigen::Vector3i a = cell_of(tlo), b = cell_of(thi);
    for (int i = a.x(); i <= b.x(); ++i)
      for (int j = a.y(); j <= b.y(); ++j)
        for (int k = a.z(); k <= b.z(); ++k) buckets_[key(i, j, k)].push_back(static_cast<int>(t));
  }
}

SurfaceDistance::Key SurfaceDistance::key(int i, int j, int k) const {
  return (static_cast<Key>(i) * (cells_.y() + 1) + j) * (cells_.z() + 1) + k;
}

Eigen::Vector3i SurfaceDistance::cell_of(const Vector3& p) const {
  const Eigen::Vector3i c = ((p - origin_) / cell_).array().floor().cast<int>().matrix();
  return c.cwiseMax(Eigen::Vector3i::Zero()).cwiseMin(cells_ - Eigen::Vector3i::Ones());
}

double SurfaceDistance::distance(const Vector3& p) const {
  if (triangles_.empty()) return std::numeric_limits<double>::infinity();
  // Search shells of cells around p's cell (clamped into the grid), nearest shell first; stop
  // once no unsearched cell can hold a nearer triangle.
  const Eigen::Vector3i centre = cell_of(p);
  const int max_shell = cells_.maxCoeff();
  double best = std::numeric_limits<double>::infinity();
  for (int r = 0; r <= max_shell; ++r) {
    for (int i = centre.x() - r; i <= centre.x() + r; ++i) {
      if (i < 0 || i >= cells_.x()) continue;
      for (int j = centre.y() - r; j <= centre.y() + r; ++j) {
        if (j < 0 || j >= cells_.y()) continue;
        for (int k = centre.z() - r; k <= centre.z() + r; ++k) {
          if (k < 0 || k >= cells_.z()) continue;
          if (std::max({std::abs(i - centre.x()), std::abs(j - centre.y()), std::abs(k - centre.z())}) != r) continue;
          const auto it = buckets_.find(key(i, j, k));
          if (it == buckets_.end()) continue;
          for (int t : it->second) {
            const auto& tri = triangles_[static_cast<size_t>(t)];
            best = std::min(best, squared_distance_to_triangle(p, vertices_[static_cast<size_t>(tri[0])],
                                                               vertices_[static_cast<size_t>(tri[1])],
                                                               vertices_[static_cast<size_t>(tri[2])]));
          }
        }
      }
    }
    // Shells 0..r are searched: a triangle not yet seen lies in shell r + 1 or beyond, at least
    // r cells from p wherever p is in (or, clamped, outside) its cell.
    const double covered = r * cell_;
    if (best <= covered * covered) break;
  }
  return std::sqrt(best);
}

}  // namespace proxfusion::mesh
