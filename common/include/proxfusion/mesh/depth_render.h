#pragma once
// Z-buffer depth rendering of triangle meshes through a pinhole camera, shared by the simulator's
// RGB-D camera (which adds colour, ids and noise on top, in robot_sim) and perception's model
// library (the partial views the camera will see of a model). Frames: the camera's optical frame
// (z forward, x right, y down); pixel centres at integer coordinates; depth in metres along the
// optical axis. Eigen and std only.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "proxfusion/common/geometry.h"
#include "proxfusion/mesh/triangle_mesh.h"

namespace proxfusion::mesh {

/// Pinhole intrinsics in pixels (Xtion-like defaults).
struct PinholeCamera {
  int width = 640;
  int height = 480;
  double fx = 570.3, fy = 570.3, cx = 319.5, cy = 239.5;
};

/// A z-buffer of inverse depth (1/z, 0 = nothing yet): triangles in the camera frame go in, the
/// caller learns through a callback which pixels each one is now the nearest surface at, and keeps
/// whatever else it wants per pixel (ids, shading) itself. Triangles are clipped against the near
/// plane; 1/z is interpolated linearly in the image, which is exact under perspective.
class ZBuffer {
 public:
  static constexpr float kDefaultNear = 0.02f;  ///< m

  /// Clears the buffer for `camera`'s image; geometry nearer than `near` (m) is clipped.
  void reset(const PinholeCamera& camera, float near = kDefaultNear);

  /// Draws triangle (a, b, c), camera frame, either winding. Calls on_nearest(pixel) (pixel =
  /// v * width + u) wherever it is nearer than what was drawn before; the buffer is updated first.
  template <class OnNearest>
  void draw(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c, OnNearest&& on_nearest);

  /// True when the whole triangle is nearer than the near plane (draw() would draw nothing).
  bool behind_near(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c) const {
    return a.z() < near_ && b.z() < near_ && c.z() < near_;
  }

  int width() const { return width_; }
  int height() const { return height_; }
  size_t size() const { return inv_depth_.size(); }
  /// 1/z at a pixel; 0 where nothing was drawn.
  float inverse_depth(size_t pixel) const { return inv_depth_[pixel]; }
  /// Depth (m) at a pixel; 0 where nothing was drawn.
  float depth(size_t pixel) const { return inv_depth_[pixel] > 0.0f ? 1.0f / inv_depth_[pixel] : 0.0f; }

 private:
  template <class OnNearest>
  void raster(const Eigen::Vector3f (&p)[3], OnNearest& on_nearest);

  int width_ = 0, height_ = 0;
  float fx_ = 0, fy_ = 0, cx_ = 0, cy_ = 0;
  float near_ = kDefaultNear;
  std::vector<float> inv_depth_;
};

/// Depth image (row-major, m along the optical axis, 0 where the mesh is not seen) of `mesh`
/// seen from a camera at X_MeshCamera.
std::vector<float> render_depth(const TriangleMesh& mesh, const Isometry3& X_MeshCamera, const PinholeCamera& camera);

/// Surface points of `mesh` visible from a camera at X_MeshCamera (one per covered pixel, the
/// nearest surface, in row-major pixel order), in the mesh frame.
std::vector<Eigen::Vector3f> render_visible_points(const TriangleMesh& mesh, const Isometry3& X_MeshCamera,
                                                   const PinholeCamera& camera);

// ------------------------------------------------------------------------------ implementation

template <class OnNearest>
void ZBuffer::draw(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                   OnNearest&& on_nearest) {
  if (behind_near(a, b, c)) return;
  // Clip against the near plane (Sutherland-Hodgman on one plane): up to 4 vertices.
  const Eigen::Vector3f in[3] = {a, b, c};
  Eigen::Vector3f poly[4];
  int count = 0;
  for (int e = 0; e < 3; ++e) {
    const Eigen::Vector3f& p = in[e];
    const Eigen::Vector3f& q = in[(e + 1) % 3];
    const bool p_in = p.z() >= near_, q_in = q.z() >= near_;
    if (p_in) poly[count++] = p;
    if (p_in != q_in) {
      const float t = (near_ - p.z()) / (q.z() - p.z());
      poly[count++] = p + t * (q - p);
    }
  }
  for (int k = 1; k + 1 < count; ++k) {
    const Eigen::Vector3f t[3] = {poly[0], poly[k], poly[k + 1]};
    raster(t, on_nearest);
  }
}

template <class OnNearest>
void ZBuffer::raster(const Eigen::Vector3f (&p)[3], OnNearest& on_nearest) {
  struct ScreenVertex {
    float u, v, inv_z;
  };
  const int w = width_, h = height_;
  ScreenVertex s[3];
  for (int i = 0; i < 3; ++i) {
    const float inv_z = 1.0f / p[i].z();
    s[i] = {fx_ * p[i].x() * inv_z + cx_, fy_ * p[i].y() * inv_z + cy_, inv_z};
  }
  // Twice the signed area, as the edge function of edge 1->2 at vertex 0 (so barycentrics are
  // positive inside whatever the winding).
  const float area = (s[0].u - s[1].u) * (s[2].v - s[1].v) - (s[0].v - s[1].v) * (s[2].u - s[1].u);
  if (std::abs(area) < 1e-12f) return;
  const float inv_area = 1.0f / area;
  const int u0 = std::max(0, static_cast<int>(std::ceil(std::min({s[0].u, s[1].u, s[2].u}))));
  const int u1 = std::min(w - 1, static_cast<int>(std::floor(std::max({s[0].u, s[1].u, s[2].u}))));
  const int v0 = std::max(0, static_cast<int>(std::ceil(std::min({s[0].v, s[1].v, s[2].v}))));
  const int v1 = std::min(h - 1, static_cast<int>(std::floor(std::max({s[0].v, s[1].v, s[2].v}))));
  if (u0 > u1 || v0 > v1) return;
  // Edge functions, stepped along rows; normalised so that inside means all three are >= 0.
  const float e0u = (s[2].v - s[1].v), e0v = -(s[2].u - s[1].u);
  const float e1u = (s[0].v - s[2].v), e1v = -(s[0].u - s[2].u);
  const float e2u = (s[1].v - s[0].v), e2v = -(s[1].u - s[0].u);
  const float sign = area > 0 ? 1.0f : -1.0f;
  const float eu[3] = {sign * e0u, sign * e1u, sign * e2u};
  const float ev[3] = {sign * e0v, sign * e1v, sign * e2v};
  const ScreenVertex* origin[3] = {&s[1], &s[2], &s[0]};
  const float inv_area_abs = sign * inv_area;
  for (int v = v0; v <= v1; ++v) {
    const float fv = static_cast<float>(v);
    // Each edge function is linear along the row: w_i(u) = c_i + eu_i u. Intersect the three
    // half-lines to get the covered span, instead of testing every pixel of the bounding box.
    float lo = static_cast<float>(u0), hi = static_cast<float>(u1);
    float c[3];
    bool empty = false;
    for (int i = 0; i < 3; ++i) {
      c[i] = -origin[i]->u * eu[i] + (fv - origin[i]->v) * ev[i];
      if (eu[i] > 1e-12f) {
        lo = std::max(lo, -c[i] / eu[i]);
      } else if (eu[i] < -1e-12f) {
        hi = std::min(hi, -c[i] / eu[i]);
      } else if (c[i] < 0.0f) {
        empty = true;
      }
    }
    if (empty) continue;
    const int ua = std::max(u0, static_cast<int>(std::ceil(lo)));
    const int ub = std::min(u1, static_cast<int>(std::floor(hi)));
    const size_t row = static_cast<size_t>(v) * static_cast<size_t>(w);
    for (int u = ua; u <= ub; ++u) {
      const float fu = static_cast<float>(u);
      // Clamp tiny negatives from rounding at the span ends.
      const float b0 = std::max(0.0f, (c[0] + eu[0] * fu) * inv_area_abs);
      const float b1 = std::max(0.0f, (c[1] + eu[1] * fu) * inv_area_abs);
      const float b2 = std::max(0.0f, (c[2] + eu[2] * fu) * inv_area_abs);
      const float inv_z = b0 * s[0].inv_z + b1 * s[1].inv_z + b2 * s[2].inv_z;
      const size_t pixel = row + static_cast<size_t>(u);
      float& nearest = inv_depth_[pixel];
      if (inv_z <= nearest) continue;
      nearest = inv_z;
      on_nearest(pixel);
    }
  }
}

}  // namespace proxfusion::mesh
