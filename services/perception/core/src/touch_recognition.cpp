// Touch recognition: model fitting of sparse proximity clouds (see touch_recognition.h). No PCL:
// uniform grids serve the nearest-neighbour queries (a few hundred points per cloud, a few
// thousand model points), and a truncated Euclidean distance transform the coarse search.
//
// Frames: B the robot base; S the support frame, B shifted by (c.x, c.y, support_z) where c is
// the centre of the cloud's x-y bounding box (small coordinates for the solver); M a model's frame
// (bottom centre at z = 0, z up). A pose under search is X_SM = (Rz(yaw), (tx, ty, 0)).
#include "proxfusion/perception/touch_recognition.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>

namespace proxfusion::perception {

namespace {

using Vec3f = Eigen::Vector3f;
using Vec2f = Eigen::Vector2f;

constexpr float kInfinity = std::numeric_limits<float>::infinity();
constexpr float kSurfaceCell = 0.004f;       // nearest-neighbour grid cell (m): two dense spacings
constexpr float kNormalRadius = 0.004f;      // surface normals from the points within this (m)
constexpr float kFieldVoxel = 0.003f;        // distance-field voxel of the coarse search (m)
constexpr float kColumnCell = 0.004f;        // column-top map cell (m)
constexpr float kPointToPoint = 0.1f;        // weight of the tangential error in refinement
constexpr float kSymmetricOutliers = 0.01f;  // fraction of turned points allowed off the surface

// Points bucketed in a uniform grid (cells in compressed rows, points sorted by cell).
class SurfaceGrid {
 public:
  SurfaceGrid() = default;
  SurfaceGrid(const Points& points, float cell) : cell_(cell) {
    if (points.empty()) return;
    Vec3f lo = points.front(), hi = points.front();
    for (const Vec3f& p : points) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    origin_ = lo - Vec3f::Constant(cell);
    dims_ = (((hi - origin_) / cell).array().floor().cast<int>() + 2).matrix();
    std::vector<int> cell_of(points.size());
    start_.assign(static_cast<size_t>(dims_.prod()) + 1, 0);
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3i c = cell_index(points[i]);
      cell_of[i] = flat(c.x(), c.y(), c.z());
      ++start_[static_cast<size_t>(cell_of[i]) + 1];
    }
    for (size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    points_.resize(points.size());
    for (size_t i = 0; i < points.size(); ++i)
      points_[static_cast<size_t>(fill[static_cast<size_t>(cell_of[i])]++)] = points[i];
  }

  const Points& points() const { return points_; }

  /// Index (into points()) of the nearest point within max_distance (m), or -1; its squared
  /// distance in *squared. Visits the cells ring by ring: a ring r cells out is at least
  /// r * cell away, so the search stops once the best is nearer than that.
  int nearest(const Vec3f& q, float max_distance, float* squared) const {
    *squared = kInfinity;
    if (points_.empty()) return -1;
    const Vec3f hi = origin_ + dims_.cast<float>() * cell_;
    const float outside = (origin_ - q).cwiseMax(q - hi).cwiseMax(0.f).norm();
    if (outside > max_distance) return -1;
    const Eigen::Vector3i c = cell_index(q);
    const int rings = static_cast<int>(std::ceil(max_distance / cell_));
    float best = max_distance * max_distance;
    int found = -1;
    for (int r = 0; r <= rings; ++r) {
      for (int i = std::max(c.x() - r, 0); i <= std::min(c.x() + r, dims_.x() - 1); ++i) {
        for (int j = std::max(c.y() - r, 0); j <= std::min(c.y() + r, dims_.y() - 1); ++j) {
          const bool on_shell = std::abs(i - c.x()) == r || std::abs(j - c.y()) == r;
          const int k_step = on_shell ? 1 : 2 * r;  // inside the shell's x-y: its top and bottom cells only
          for (int k = c.z() - r; k <= c.z() + r; k += k_step) {
            if (k >= 0 && k < dims_.z()) scan(flat(i, j, k), q, &best, &found);
          }
        }
      }
      if (found >= 0 && best <= (r * cell_) * (r * cell_)) break;
    }
    if (found >= 0) *squared = best;
    return found;
  }

  /// Calls visit(index) for every point within `radius` of q.
  template <class Visit>
  void for_each_within(const Vec3f& q, float radius, Visit visit) const {
    if (points_.empty()) return;
    const Eigen::Vector3i lo = cell_index(q - Vec3f::Constant(radius)).cwiseMax(0);
    const Eigen::Vector3i hi = cell_index(q + Vec3f::Constant(radius)).cwiseMin(dims_ - Eigen::Vector3i::Ones());
    for (int i = lo.x(); i <= hi.x(); ++i) {
      for (int j = lo.y(); j <= hi.y(); ++j) {
        for (int k = lo.z(); k <= hi.z(); ++k) {
          const int c = flat(i, j, k);
          for (int n = start_[static_cast<size_t>(c)]; n < start_[static_cast<size_t>(c) + 1]; ++n) {
            if ((points_[static_cast<size_t>(n)] - q).squaredNorm() <= radius * radius) visit(n);
          }
        }
      }
    }
  }

 private:
  Eigen::Vector3i cell_index(const Vec3f& p) const { return ((p - origin_) / cell_).array().floor().cast<int>(); }
  int flat(int i, int j, int k) const { return (i * dims_.y() + j) * dims_.z() + k; }
  void scan(int c, const Vec3f& q, float* best, int* found) const {
    for (int n = start_[static_cast<size_t>(c)]; n < start_[static_cast<size_t>(c) + 1]; ++n) {
      const float d = (points_[static_cast<size_t>(n)] - q).squaredNorm();
      if (d < *best) {
        *best = d;
        *found = n;
      }
    }
  }

  Vec3f origin_ = Vec3f::Zero();
  float cell_ = 1.f;
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  std::vector<int> start_;
  Points points_;
};

// Squared distances d[q] = min_p (q - p)^2 + f[p] along one line and the minimising p
// (Felzenszwalb & Huttenlocher's lower envelope of parabolas). f is replaced by d.
void distance_transform_line(std::vector<double>* f_and_d, std::vector<int>* site) {
  std::vector<double>& f = *f_and_d;
  const int n = static_cast<int>(f.size());
  const std::vector<double> source = f;
  std::vector<int> v(static_cast<size_t>(n), 0);
  std::vector<double> z(static_cast<size_t>(n) + 1, 0.0);
  const auto meet = [&](int q, int p) {
    return ((source[static_cast<size_t>(q)] + q * q) - (source[static_cast<size_t>(p)] + p * p)) / (2.0 * (q - p));
  };
  int k = 0;
  z[0] = -std::numeric_limits<double>::infinity();
  z[1] = std::numeric_limits<double>::infinity();
  for (int q = 1; q < n; ++q) {
    double s = meet(q, v[static_cast<size_t>(k)]);
    while (s <= z[static_cast<size_t>(k)]) {
      --k;
      s = meet(q, v[static_cast<size_t>(k)]);
    }
    ++k;
    v[static_cast<size_t>(k)] = q;
    z[static_cast<size_t>(k)] = s;
    z[static_cast<size_t>(k) + 1] = std::numeric_limits<double>::infinity();
  }
  site->resize(static_cast<size_t>(n));
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[static_cast<size_t>(k) + 1] < q) ++k;
    const int p = v[static_cast<size_t>(k)];
    f[static_cast<size_t>(q)] = (q - p) * (q - p) + source[static_cast<size_t>(p)];
    (*site)[static_cast<size_t>(q)] = p;
  }
}

// Distance (m) from any point to the nearest voxel holding a surface point, at most `truncation`,
// and a surface point of that voxel: an exact Euclidean distance (and feature) transform of the
// voxels, so a lookup is one array read. Both are off by at most a voxel's diagonal.
class DistanceField {
 public:
  DistanceField() = default;
  DistanceField(const Points& surface, float voxel, float truncation) : voxel_(voxel), truncation_(truncation) {
    if (surface.empty()) return;
    Vec3f lo = surface.front(), hi = surface.front();
    for (const Vec3f& p : surface) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    origin_ = lo - Vec3f::Constant(truncation + voxel);
    dims_ = (((hi + Vec3f::Constant(truncation + voxel) - origin_) / voxel).array().ceil().cast<int>()).matrix();
    constexpr double kFar = 1e20;  // "no seed" (squared voxel units): finite, so the envelope maths holds
    const size_t cells = static_cast<size_t>(dims_.prod());
    std::vector<double> d(cells, kFar);
    point_.assign(cells, -1);  // per voxel: first the surface point in it, at the end its nearest seed's
    for (size_t i = 0; i < surface.size(); ++i) {
      const size_t c = static_cast<size_t>(flat(cell_index(surface[i])));
      d[c] = 0.0;
      if (point_[c] < 0) point_[c] = static_cast<int>(i);
    }
    std::vector<double> line;
    std::vector<int> line_point, site;
    for (int axis = 0; axis < 3; ++axis) {
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      line.resize(static_cast<size_t>(dims_[axis]));
      line_point.resize(static_cast<size_t>(dims_[axis]));
      for (int i = 0; i < dims_[a]; ++i) {
        for (int j = 0; j < dims_[b]; ++j) {
          Eigen::Vector3i c;
          c[a] = i;
          c[b] = j;
          for (int t = 0; t < dims_[axis]; ++t) {
            c[axis] = t;
            line[static_cast<size_t>(t)] = d[static_cast<size_t>(flat(c))];
            line_point[static_cast<size_t>(t)] = point_[static_cast<size_t>(flat(c))];
          }
          distance_transform_line(&line, &site);
          for (int t = 0; t < dims_[axis]; ++t) {
            c[axis] = t;
            d[static_cast<size_t>(flat(c))] = line[static_cast<size_t>(t)];
            point_[static_cast<size_t>(flat(c))] = line_point[static_cast<size_t>(site[static_cast<size_t>(t)])];
          }
        }
      }
    }
    distance_.resize(cells);
    for (size_t i = 0; i < cells; ++i) {
      distance_[i] = std::min(static_cast<float>(std::sqrt(d[i]) * voxel), truncation);
      if (distance_[i] >= truncation) point_[i] = -1;
    }
  }

  float operator()(const Vec3f& p) const {
    const Eigen::Vector3i c = cell_index(p);
    return inside(c) ? distance_[static_cast<size_t>(flat(c))] : truncation_;
  }
  /// Index of a surface point near the nearest one (off by up to two voxel diagonals), or -1
  /// beyond the truncation.
  int near_point(const Vec3f& p) const {
    const Eigen::Vector3i c = cell_index(p);
    return inside(c) ? point_[static_cast<size_t>(flat(c))] : -1;
  }

 private:
  Eigen::Vector3i cell_index(const Vec3f& p) const { return ((p - origin_) / voxel_).array().floor().cast<int>(); }
  bool inside(const Eigen::Vector3i& c) const { return (c.array() >= 0).all() && (c.array() < dims_.array()).all(); }
  int flat(const Eigen::Vector3i& c) const { return (c.x() * dims_.y() + c.y()) * dims_.z() + c.z(); }
  Vec3f origin_ = Vec3f::Zero();
  float voxel_ = 1.f, truncation_ = 0.f;
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  std::vector<float> distance_;
  std::vector<int> point_;  // surface point index per voxel, -1 beyond the truncation
};

// The highest surface point of every x-y column of a model: what a fingertip coming down would
// meet first, so below it (and away from the surface) is solid. The dense surface is seen from
// above, so a cup's cavity column tops out at its inner bottom and stays free.
class ColumnTops {
 public:
  ColumnTops() = default;
  ColumnTops(const Points& surface, float cell) : cell_(cell) {
    if (surface.empty()) return;
    Vec2f lo = surface.front().head<2>(), hi = lo;
    for (const Vec3f& p : surface) {
      lo = lo.cwiseMin(p.head<2>());
      hi = hi.cwiseMax(p.head<2>());
    }
    origin_ = lo;
    dims_ = (((hi - lo) / cell).array().floor().cast<int>() + 1).matrix();
    top_.assign(static_cast<size_t>(dims_.prod()), -kInfinity);
    for (const Vec3f& p : surface) {
      float& top = top_[static_cast<size_t>(index(p.x(), p.y()))];
      top = std::max(top, p.z());
    }
    for (int i = 0; i < dims_.x(); ++i) {
      for (int j = 0; j < dims_.y(); ++j) {
        if (top_[static_cast<size_t>(i * dims_.y() + j)] > -kInfinity) {
          footprint_.emplace_back(origin_.x() + (i + 0.5f) * cell, origin_.y() + (j + 0.5f) * cell);
        }
      }
    }
  }
  /// Height of the column's highest surface point (model frame, m); -inf off the footprint.
  float top(float x, float y) const {
    const int i = static_cast<int>(std::floor((x - origin_.x()) / cell_));
    const int j = static_cast<int>(std::floor((y - origin_.y()) / cell_));
    if (i < 0 || j < 0 || i >= dims_.x() || j >= dims_.y()) return -kInfinity;
    return top_[static_cast<size_t>(i * dims_.y() + j)];
  }
  /// Centres of the columns that hold surface (model frame x-y, m).
  const std::vector<Vec2f>& footprint() const { return footprint_; }

 private:
  int index(float x, float y) const {
    const int i = std::clamp(static_cast<int>(std::floor((x - origin_.x()) / cell_)), 0, dims_.x() - 1);
    const int j = std::clamp(static_cast<int>(std::floor((y - origin_.y()) / cell_)), 0, dims_.y() - 1);
    return i * dims_.y() + j;
  }
  Vec2f origin_ = Vec2f::Zero();
  float cell_ = 1.f;
  Eigen::Vector2i dims_ = Eigen::Vector2i::Zero();
  std::vector<float> top_;
  std::vector<Vec2f> footprint_;
};

float coarse_truncation(const TouchRecognitionSettings& s) {
  // Twice the outlier distance: a coarse pose a grid step and a yaw step off still has a slope.
  return static_cast<float>(2.0 * s.outlier_sigmas * s.noise_m);
}

// A distance-field value is the distance between voxel centres, so the true distance to the
// surface is within this of it (a half diagonal at each end).
constexpr float kFieldSlack = 1.7320508f * kFieldVoxel;

// How far the distance field reaches: beyond the coarse cap and far enough to tell that a point
// has no surface within refinement's or scoring's reach, before searching the grid for it.
float field_truncation(const TouchRecognitionSettings& s) {
  const double reach = std::max({s.refine_max_distance_m, s.outlier_sigmas * s.noise_m, s.inside_margin_m});
  return std::max(coarse_truncation(s), static_cast<float>(reach) + kFieldSlack + kFieldVoxel);
}

// Whether `field` says p has no surface point within `distance` (so the grid need not look).
bool surely_farther(float field, float distance) { return field > distance + kFieldSlack; }

struct Pose {
  float yaw = 0.f;
  Vec2f t = Vec2f::Zero();  // model origin in S (x, y)
  Eigen::Matrix2f rotation() const {
    const float c = std::cos(yaw), s = std::sin(yaw);
    return (Eigen::Matrix2f() << c, -s, s, c).finished();
  }
  /// p_M of a point p_S.
  Vec3f to_model(const Vec3f& p) const {
    const Vec2f xy = rotation().transpose() * (p.head<2>() - t);
    return {xy.x(), xy.y(), p.z()};
  }
  /// p_S of a point p_M.
  Vec3f to_support(const Vec3f& p) const {
    const Vec2f xy = rotation() * p.head<2>() + t;
    return {xy.x(), xy.y(), p.z()};
  }
};

// A model's search structures, all in its frame M.
struct PreparedModel {
  const Model* model = nullptr;
  SurfaceGrid surface;
  std::vector<Vec3f> normals;  // unit, per surface().points(); zero where too few neighbours
  DistanceField field;
  ColumnTops tops;
  Vec2f axis = Vec2f::Zero();  // x-y centre of the dense surface's bounds: the axis of a round body
  float top_z = 0.f;
  bool symmetric = false;
};

PreparedModel prepare(const Model& model, const TouchRecognitionSettings& settings) {
  PreparedModel m;
  m.model = &model;
  m.surface = SurfaceGrid(model.dense, kSurfaceCell);
  const Points& points = m.surface.points();
  m.normals.assign(points.size(), Vec3f::Zero());
  for (size_t i = 0; i < points.size(); ++i) {
    Vec3f sum = Vec3f::Zero();
    Eigen::Matrix3f outer = Eigen::Matrix3f::Zero();
    int n = 0;
    m.surface.for_each_within(points[i], kNormalRadius, [&](int k) {
      const Vec3f& p = points[static_cast<size_t>(k)];
      sum += p;
      outer += p * p.transpose();
      ++n;
    });
    if (n < 5) continue;
    const Vec3f mean = sum / static_cast<float>(n);
    const Eigen::Matrix3f covariance = outer / static_cast<float>(n) - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> solver;
    solver.computeDirect(covariance);
    m.normals[i] = solver.eigenvectors().col(0).normalized();  // smallest eigenvalue first
  }
  m.field = DistanceField(points, kFieldVoxel, field_truncation(settings));  // indices as the grid's
  m.tops = ColumnTops(model.dense, kColumnCell);
  Vec3f lo = Vec3f::Constant(kInfinity), hi = -lo;
  for (const Vec3f& p : model.dense) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  m.axis = ((lo + hi) / 2).head<2>();
  m.top_z = hi.z();
  // Rotationally symmetric: the surface turned about the axis by a few unrelated angles lands on
  // itself. Angles that are no simple fraction of a turn, so a square box (symmetric by 90 deg
  // turns only) does not pass.
  const size_t step = std::max<size_t>(1, model.dense.size() / 600);
  size_t tested = 0, off = 0;
  for (const float angle : {0.41f, 1.13f, 1.87f, 2.71f, 3.59f, 4.43f, 5.29f}) {
    const Eigen::Matrix2f R = Pose{angle, Vec2f::Zero()}.rotation();
    for (size_t i = 0; i < model.dense.size(); i += step) {
      const Vec3f& p = model.dense[i];
      const Vec2f xy = R * (p.head<2>() - m.axis) + m.axis;
      off += m.field(Vec3f(xy.x(), xy.y(), p.z())) > settings.symmetry_tolerance_m ? 1 : 0;
      ++tested;
    }
  }
  m.symmetric = tested > 0 && off <= static_cast<size_t>(kSymmetricOutliers * static_cast<float>(tested));
  return m;
}

// What one call knows about its cloud.
struct CloudContext {
  Points points;     // S frame, thinned to max_points
  Points coarse;     // an even subset for the coarse search
  SurfaceGrid plan;  // the points flattened to z = 0, cell coverage_radius: "is anything near (x, y)?"
  float measured_top = 0.f;
  Vector3 origin_B = Vector3::Zero();  // origin of S in B
};

struct Evaluation {
  double cost = 0, rms = 0, inliers = 0, inside = 0, coverage = 0, top_error = 0;
};

Evaluation evaluate(const PreparedModel& m, const Pose& pose, const CloudContext& cloud,
                    const TouchRecognitionSettings& s) {
  Evaluation e;
  const double outlier = s.outlier_sigmas * s.noise_m;
  const float reach = static_cast<float>(std::max(outlier, s.inside_margin_m)) * 1.01f;
  const double cap = s.outlier_sigmas * s.outlier_sigmas;
  double residual = 0, squared = 0;
  int inliers = 0, inside = 0;
  for (const Vec3f& q : cloud.points) {
    const Vec3f p = pose.to_model(q);
    float d2;
    const double d =
        !surely_farther(m.field(p), reach) && m.surface.nearest(p, reach, &d2) >= 0 ? std::sqrt(d2) : reach;
    residual += std::min(d * d / (s.noise_m * s.noise_m), cap);
    squared += std::min(d, outlier) * std::min(d, outlier);
    inliers += d <= outlier ? 1 : 0;
    if (d > s.inside_margin_m && p.z() < m.tops.top(p.x(), p.y()) - s.inside_margin_m) ++inside;
  }
  const double n = static_cast<double>(cloud.points.size());
  e.rms = std::sqrt(squared / n);
  e.inliers = inliers / n;
  e.inside = inside / n;
  int covered = 0;
  const float radius = static_cast<float>(s.coverage_radius_m);
  for (const Vec2f& c : m.tops.footprint()) {
    const Vec3f at = pose.to_support(Vec3f(c.x(), c.y(), 0.f));
    float d2;
    covered += cloud.plan.nearest(Vec3f(at.x(), at.y(), 0.f), radius, &d2) >= 0 ? 1 : 0;
  }
  e.coverage = m.tops.footprint().empty() ? 0.0 : static_cast<double>(covered) / m.tops.footprint().size();
  e.top_error = m.top_z - cloud.measured_top;
  const double height = std::max(0.0, std::abs(e.top_error) - s.top_tolerance_m) / s.noise_m;
  e.cost = residual / n + s.inside_weight * cap * e.inside + s.height_weight * std::min(height * height, cap) +
           s.coverage_weight * cap * (1.0 - e.coverage);
  return e;
}

// The coarse score of a pose: the same residual and inside terms as evaluate(), on the coarse
// points and the distance field.
float coarse_cost(const PreparedModel& m, const Pose& pose, const CloudContext& cloud,
                  const TouchRecognitionSettings& s) {
  const float sigma2 = static_cast<float>(s.noise_m * s.noise_m);
  const float cap = coarse_truncation(s) * coarse_truncation(s) / sigma2;
  const float inside_cost = static_cast<float>(s.inside_weight * s.outlier_sigmas * s.outlier_sigmas);
  const float margin = static_cast<float>(s.inside_margin_m);
  const Eigen::Matrix2f Rt = pose.rotation().transpose();
  float sum = 0;
  for (const Vec3f& q : cloud.coarse) {
    const Vec2f xy = Rt * (q.head<2>() - pose.t);
    const Vec3f p(xy.x(), xy.y(), q.z());
    const float d = m.field(p);
    sum += std::min(d * d / sigma2, cap);  // the cap is below the field's truncation
    if (d > margin && p.z() < m.tops.top(p.x(), p.y()) - margin) sum += inside_cost;
  }
  return sum / static_cast<float>(cloud.coarse.size());
}

// The best few distinct poses of a grid over the axis position (and yaw, unless symmetric).
std::vector<Pose> coarse_search(const PreparedModel& m, const CloudContext& cloud, const TouchRecognitionSettings& s) {
  struct Scored {
    float cost;
    Pose pose;
    Vec2f axis;  // where the model's axis lands in S
  };
  std::vector<Scored> all;
  const int half = static_cast<int>(std::floor(s.search_radius_m / s.coarse_step_m));
  const int yaws = m.symmetric ? 1 : s.yaw_steps;
  for (int k = 0; k < yaws; ++k) {
    Pose pose;
    pose.yaw = static_cast<float>(2 * M_PI * k / yaws);
    const Vec2f turned_axis = pose.rotation() * m.axis;
    for (int i = -half; i <= half; ++i) {
      for (int j = -half; j <= half; ++j) {
        const Vec2f axis(static_cast<float>(i * s.coarse_step_m), static_cast<float>(j * s.coarse_step_m));
        pose.t = axis - turned_axis;
        all.push_back({coarse_cost(m, pose, cloud, s), pose, axis});
      }
    }
  }
  std::sort(all.begin(), all.end(), [](const Scored& a, const Scored& b) { return a.cost < b.cost; });
  // Distinct: the axis 1 cm apart or the yaw 30 deg apart.
  std::vector<Scored> kept;
  for (const Scored& c : all) {
    if (static_cast<int>(kept.size()) >= s.refine_starts) break;
    const bool distinct = std::all_of(kept.begin(), kept.end(), [&](const Scored& k) {
      return (k.axis - c.axis).norm() > 0.01f || std::abs(wrap_angle(k.pose.yaw - c.pose.yaw)) > M_PI / 6;
    });
    if (distinct) kept.push_back(c);
  }
  std::vector<Pose> poses;
  for (const Scored& k : kept) poses.push_back(k.pose);
  return poses;
}

// Robust Gauss-Newton over (tx, ty, yaw) (symmetric: tx, ty): residual e = q - (R s + t) of each
// point q against its nearest model point s, weighted by M = n n^T + kPointToPoint (I - n n^T)
// (mostly along the surface normal n, so points on a flat top do not hold x-y back) and a Cauchy
// weight of scale 2 noise_m. Rotation is about the cloud's centre, for conditioning.
Pose refine(const PreparedModel& m, Pose pose, const CloudContext& cloud, const TouchRecognitionSettings& s) {
  const float max_distance = static_cast<float>(s.refine_max_distance_m);
  const float scale2 = static_cast<float>(4 * s.noise_m * s.noise_m);
  const float near = static_cast<float>(s.outlier_sigmas * s.noise_m);
  Vec2f centre = Vec2f::Zero();
  for (const Vec3f& q : cloud.points) centre += q.head<2>();
  centre /= static_cast<float>(cloud.points.size());
  const int dof = m.symmetric ? 2 : 3;
  const Points& surface = m.surface.points();
  for (int iteration = 0; iteration < s.refine_iterations; ++iteration) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    const Eigen::Matrix2f R = pose.rotation();
    int used = 0;
    for (const Vec3f& q : cloud.points) {
      const Vec3f p = pose.to_model(q);
      const float field = m.field(p);
      if (surely_farther(field, max_distance)) continue;
      // Near the surface the exact nearest point; farther, where the Cauchy weight is small, the
      // field's (a grid search that far visits hundreds of cells).
      float d2;
      int k;
      if (field <= near) {
        k = m.surface.nearest(p, std::min(max_distance, field + kFieldSlack), &d2);
      } else {
        k = m.field.near_point(p);
        if (k >= 0) d2 = (surface[static_cast<size_t>(k)] - p).squaredNorm();
      }
      if (k < 0 || d2 > max_distance * max_distance) continue;
      const Vec3f f = pose.to_support(surface[static_cast<size_t>(k)]);
      const Vec3f e = q - f;
      const Vec2f n_xy = R * m.normals[static_cast<size_t>(k)].head<2>();
      const Vec3f n(n_xy.x(), n_xy.y(), m.normals[static_cast<size_t>(k)].z());
      const Eigen::Matrix3f M = n * n.transpose() + kPointToPoint * (Eigen::Matrix3f::Identity() - n * n.transpose());
      const float w = 1.f / (1.f + d2 / scale2);
      // de/d(tx, ty, yaw): -x, -y, -z x (f - centre).
      Eigen::Matrix3f J = Eigen::Matrix3f::Zero();
      J(0, 0) = -1;
      J(1, 1) = -1;
      J(0, 2) = f.y() - centre.y();
      J(1, 2) = -(f.x() - centre.x());
      H += (w * J.transpose() * M * J).cast<double>();
      g += (w * J.transpose() * M * e).cast<double>();
      ++used;
    }
    if (used < 3) break;
    Eigen::Vector3d step = Eigen::Vector3d::Zero();
    H.diagonal().array() += 1e-9;  // a flat patch alone leaves x-y free: keep the solve defined
    step.head(dof) = H.topLeftCorner(dof, dof).ldlt().solve(-g.head(dof));
    if (!step.allFinite()) break;
    // Turn by step.z about the centre, then shift by step.xy.
    const float turn = static_cast<float>(step.z());
    const Eigen::Matrix2f D = Pose{turn, Vec2f::Zero()}.rotation();
    pose.t = D * (pose.t - centre) + centre + step.head<2>().cast<float>();
    pose.yaw = static_cast<float>(wrap_angle(pose.yaw + turn));
    if (step.head<2>().norm() < 1e-5 && std::abs(step.z()) < 1e-4) break;
  }
  return pose;
}

TouchMatch match(const PreparedModel& m, const CloudContext& cloud, const TouchRecognitionSettings& s) {
  TouchMatch best;
  best.cost = std::numeric_limits<double>::infinity();
  for (const Pose& start : coarse_search(m, cloud, s)) {
    const Pose pose = refine(m, start, cloud, s);
    const Evaluation e = evaluate(m, pose, cloud, s);
    if (e.cost >= best.cost) continue;
    best.cost = e.cost;
    best.rms_m = e.rms;
    best.inlier_fraction = e.inliers;
    best.inside_fraction = e.inside;
    best.coverage = e.coverage;
    best.top_error_m = e.top_error;
    const double yaw = m.symmetric ? 0.0 : pose.yaw;
    Vec2f t = pose.t;
    if (m.symmetric) t = pose.t + pose.rotation() * m.axis - m.axis;  // the same axis, yaw 0
    best.X_BaseModel = Isometry3::Identity();
    best.X_BaseModel.linear() = rotation_z(yaw);
    best.X_BaseModel.translation() = cloud.origin_B + Vector3(t.x(), t.y(), 0.0);
  }
  best.label = m.model->name;
  best.symmetric = m.symmetric;
  best.points = static_cast<int>(cloud.points.size());
  return best;
}

// Indices of the models to try, checking the names.
std::vector<int> resolve_candidates(const ModelLibrary& library, const std::vector<std::string>& candidates) {
  std::vector<int> out;
  if (candidates.empty()) {
    for (size_t i = 0; i < library.models.size(); ++i) {
      if (library.models[i].touch) out.push_back(static_cast<int>(i));
    }
    if (out.empty()) throw std::invalid_argument("touch recognition: the model library has no model for touch");
    return out;
  }
  std::set<std::string> seen;
  for (const std::string& name : candidates) {
    if (!seen.insert(name).second)
      throw std::invalid_argument("touch recognition: candidate '" + name + "' is listed twice");
    const int index = library.find(name);
    if (index < 0) {
      std::string known;
      for (const Model& model : library.models) known += (known.empty() ? "" : ", ") + model.name;
      throw std::invalid_argument("touch recognition: no model '" + name + "' in the library (it has " + known + ")");
    }
    out.push_back(index);
  }
  return out;
}

CloudContext make_context(const std::vector<Vector3>& points, double support_z, const TouchRecognitionSettings& s) {
  if (!std::isfinite(support_z)) throw std::invalid_argument("touch recognition: support_z is not finite");
  if (points.size() < static_cast<size_t>(s.min_points)) {
    throw std::invalid_argument("touch recognition needs at least " + std::to_string(s.min_points) + " points, got " +
                                std::to_string(points.size()));
  }
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite())
      throw std::invalid_argument("touch recognition: point " + std::to_string(i) + " is not finite");
  }
  Vector3 lo = points.front(), hi = points.front();
  for (const Vector3& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  CloudContext c;
  c.origin_B = Vector3((lo.x() + hi.x()) / 2, (lo.y() + hi.y()) / 2, support_z);
  const size_t step = (points.size() + static_cast<size_t>(s.max_points) - 1) / static_cast<size_t>(s.max_points);
  for (size_t i = 0; i < points.size(); i += step) c.points.push_back((points[i] - c.origin_B).cast<float>());
  const size_t coarse_step = std::max<size_t>(1, c.points.size() / static_cast<size_t>(s.coarse_points));
  for (size_t i = 0; i < c.points.size(); i += coarse_step) c.coarse.push_back(c.points[i]);
  Points flat;
  float highest = -kInfinity;
  for (const Vec3f& p : c.points) {
    flat.emplace_back(p.x(), p.y(), 0.f);
    highest = std::max(highest, p.z());
  }
  c.plan = SurfaceGrid(flat, static_cast<float>(s.coverage_radius_m));
  std::vector<float> band;
  for (const Vec3f& p : c.points) {
    if (p.z() >= highest - static_cast<float>(s.top_band_m)) band.push_back(p.z());
  }
  std::nth_element(band.begin(), band.begin() + static_cast<long>(band.size() / 2), band.end());
  c.measured_top = band[band.size() / 2];
  return c;
}

// Confidences from the costs (documented at TouchRecognitionSettings::temperature), best first.
void normalise(std::vector<TouchMatch>* matches, const TouchRecognitionSettings& s) {
  std::sort(matches->begin(), matches->end(), [](const TouchMatch& a, const TouchMatch& b) { return a.cost < b.cost; });
  const double best = matches->front().cost;
  const double temperature = s.temperature * std::max(1.0, best / s.good_fit_cost);
  double sum = 0;
  for (TouchMatch& m : *matches) {
    m.confidence = std::exp(-(m.cost - best) / temperature);
    sum += m.confidence;
  }
  for (TouchMatch& m : *matches) m.confidence /= sum;
}

std::vector<TouchMatch> recognize_prepared(const std::vector<const PreparedModel*>& models,
                                           const std::vector<Vector3>& points, double support_z,
                                           const TouchRecognitionSettings& s) {
  const CloudContext cloud = make_context(points, support_z, s);
  std::vector<TouchMatch> matches;
  for (const PreparedModel* m : models) matches.push_back(match(*m, cloud, s));
  normalise(&matches, s);
  return matches;
}

}  // namespace

void TouchRecognitionSettings::validate() const {
  const auto positive = [](const char* name, double value) {
    if (!(value > 0) || !std::isfinite(value)) {
      throw std::invalid_argument(std::string("TouchRecognitionSettings.") + name + " must be > 0, is " +
                                  std::to_string(value));
    }
  };
  const auto non_negative = [](const char* name, double value) {
    if (!(value >= 0) || !std::isfinite(value)) {
      throw std::invalid_argument(std::string("TouchRecognitionSettings.") + name + " must be >= 0, is " +
                                  std::to_string(value));
    }
  };
  positive("noise_m", noise_m);
  positive("outlier_sigmas", outlier_sigmas);
  positive("inside_margin_m", inside_margin_m);
  non_negative("inside_weight", inside_weight);
  non_negative("top_band_m", top_band_m);
  non_negative("top_tolerance_m", top_tolerance_m);
  non_negative("height_weight", height_weight);
  positive("coverage_radius_m", coverage_radius_m);
  non_negative("coverage_weight", coverage_weight);
  non_negative("search_radius_m", search_radius_m);
  positive("coarse_step_m", coarse_step_m);
  positive("yaw_steps", yaw_steps);
  positive("coarse_points", coarse_points);
  positive("refine_starts", refine_starts);
  non_negative("refine_iterations", refine_iterations);
  positive("refine_max_distance_m", refine_max_distance_m);
  positive("symmetry_tolerance_m", symmetry_tolerance_m);
  positive("max_points", max_points);
  positive("min_points", min_points);
  positive("temperature", temperature);
  positive("good_fit_cost", good_fit_cost);
}

struct TouchRecognizer::Impl {
  std::vector<PreparedModel> models;  // one per library model, same order
};

TouchRecognizer::TouchRecognizer(std::shared_ptr<const ModelLibrary> library, const TouchRecognitionSettings& settings)
    : library_(std::move(library)), settings_(settings), impl_(std::make_unique<Impl>()) {
  settings_.validate();
  for (const Model& model : library_->models) impl_->models.push_back(prepare(model, settings_));
}

TouchRecognizer::~TouchRecognizer() = default;

std::vector<TouchMatch> TouchRecognizer::recognize(const std::vector<std::string>& candidates,
                                                   const std::vector<Vector3>& points, double support_z) const {
  std::vector<const PreparedModel*> models;
  for (int index : resolve_candidates(*library_, candidates))
    models.push_back(&impl_->models[static_cast<size_t>(index)]);
  return recognize_prepared(models, points, support_z, settings_);
}

std::vector<TouchMatch> recognize_from_touch(const ModelLibrary& library, const std::vector<std::string>& candidates,
                                             const std::vector<Vector3>& points, double support_z,
                                             const TouchRecognitionSettings& settings) {
  settings.validate();
  const std::vector<int> indices = resolve_candidates(library, candidates);
  make_context(points, support_z, settings);  // bad input fails before any model is prepared
  std::vector<PreparedModel> prepared;
  prepared.reserve(indices.size());
  for (int index : indices) prepared.push_back(prepare(library.models[static_cast<size_t>(index)], settings));
  std::vector<const PreparedModel*> models;
  for (const PreparedModel& m : prepared) models.push_back(&m);
  return recognize_prepared(models, points, support_z, settings);
}

}  // namespace proxfusion::perception
