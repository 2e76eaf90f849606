#include "proxfusion/perception/handle.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace proxfusion::perception {

bool in_handle_ring(const Vector3& p, const Vector3& axis_point, const Vector3& normal, double body_radius,
                    const HandleParams& params) {
  const Vector3 n = normal.normalized();
  const Vector3 d = p - axis_point;
  const double r = (d - d.dot(n) * n).norm();
  return r > body_radius + params.margin_m && r < 3 * body_radius;
}

HandleResult detect_handle(const Points& points, const Points& nearby, const Plane& table, double body_radius,
                           const Vector3& viewpoint, const HandleParams& params) {
  HandleResult result;
  const double R = body_radius;
  if (!(R > 0)) {
    result.reason = "no body radius";
    return result;
  }
  if (points.size() < 10) {
    result.reason = "too few points";
    return result;
  }
  // Plane coordinates: the axis is the table normal, so the body is a circle in (u, v).
  const Vector3 n = table.normal.normalized();
  const Vector3 u = n.unitOrthogonal(), v = n.cross(u);
  const Vector3 origin = -table.offset * n;
  std::vector<Eigen::Vector2d> q(points.size());
  std::vector<double> height(points.size());
  double top = -1e9;
  for (size_t i = 0; i < points.size(); ++i) {
    const Vector3 p = points[i].cast<double>() - origin;
    q[i] = Eigen::Vector2d(p.dot(u), p.dot(v));
    height[i] = p.dot(n);
    top = std::max(top, height[i]);
  }
  const Eigen::Vector2d eye((viewpoint - origin).dot(u), (viewpoint - origin).dot(v));

  // RANSAC: two points and the known radius give two centres; the body's centre lies beyond its
  // visible surface, so the one farther from the sensor is taken.
  std::mt19937 rng(11);
  std::uniform_int_distribution<size_t> pick(0, q.size() - 1);
  size_t best_inliers = 0;
  Eigen::Vector2d best = Eigen::Vector2d::Zero();
  const auto count_inliers = [&](const Eigen::Vector2d& c) {
    size_t inliers = 0;
    for (const Eigen::Vector2d& p : q) inliers += std::abs((p - c).norm() - R) < params.body_band_m ? 1 : 0;
    return inliers;
  };
  for (int iteration = 0; iteration < params.ransac_iterations; ++iteration) {
    const Eigen::Vector2d a = q[pick(rng)], b = q[pick(rng)];
    const double chord = (a - b).norm();
    if (chord < 0.2 * R || chord > 2 * R) continue;
    const Eigen::Vector2d mid = (a + b) / 2;
    const Eigen::Vector2d perpendicular = Eigen::Vector2d(-(b - a).y(), (b - a).x()) / chord;
    const double h = std::sqrt(std::max(0.0, R * R - chord * chord / 4));
    const Eigen::Vector2d c1 = mid + h * perpendicular, c2 = mid - h * perpendicular;
    const Eigen::Vector2d c = (c1 - eye).norm() > (c2 - eye).norm() ? c1 : c2;
    const size_t inliers = count_inliers(c);
    if (inliers > best_inliers) {
      best_inliers = inliers;
      best = c;
    }
  }
  // The body is most of a mug's points (70-85 % in the synthetic views: the rest is the inside,
  // the rim and the handle); a circle through a fifth of them is a coincidence.
  if (best_inliers < std::max<size_t>(10, points.size() * 2 / 5)) {
    result.reason = "no body of radius " + std::to_string(R) + " m in the points";
    return result;
  }
  // Least squares on the centre (radius fixed) over the body points.
  Eigen::Vector2d centre = best;
  for (int iteration = 0; iteration < 8; ++iteration) {
    Eigen::Matrix2d JtJ = Eigen::Matrix2d::Zero();
    Eigen::Vector2d Jtr = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& p : q) {
      const Eigen::Vector2d d = p - centre;
      const double r = d.norm();
      if (r < 1e-9 || std::abs(r - R) >= params.body_band_m) continue;
      const Eigen::Vector2d J = -d / r;
      JtJ += J * J.transpose();
      Jtr += J * (r - R);
    }
    const Eigen::Vector2d step = JtJ.ldlt().solve(-Jtr);
    if (!step.allFinite()) break;
    centre += step;
    if (step.norm() < 1e-6) break;
  }
  // A body is seen around a good part of its circle; a flat face touching the circle is not.
  std::vector<double> angles;
  for (const Eigen::Vector2d& p : q) {
    if (std::abs((p - centre).norm() - R) < params.body_band_m)
      angles.push_back(std::atan2(p.y() - centre.y(), p.x() - centre.x()));
  }
  std::sort(angles.begin(), angles.end());
  double largest_gap = angles.empty() ? 2 * M_PI : 2 * M_PI - (angles.back() - angles.front());
  for (size_t i = 1; i < angles.size(); ++i) largest_gap = std::max(largest_gap, angles[i] - angles[i - 1]);
  const double arc = 2 * M_PI - largest_gap;
  result.body_points = static_cast<int>(angles.size());
  if (arc < params.min_body_arc_deg * M_PI / 180) {
    result.reason = "no body: points on the circle span only " + std::to_string(arc * 180 / M_PI) + " degrees";
    return result;
  }
  result.axis_found = true;
  result.axis_point = origin + centre.x() * u + centre.y() * v;

  // Handle: beyond the radius by the margin (and not absurdly far: a stray point is no handle),
  // below the rim.
  Vector3 sum = Vector3::Zero();
  Eigen::Vector2d sum2 = Eigen::Vector2d::Zero();
  for (size_t i = 0; i < q.size(); ++i) {
    const double r = (q[i] - centre).norm();
    if (r > R + params.margin_m && r < 3 * R && height[i] < top - params.rim_margin_m) {
      ++result.points;
      sum += points[i].cast<double>();
      sum2 += q[i];
    }
  }
  for (const Eigen::Vector3f& point : nearby) {
    const Vector3 p = point.cast<double>() - origin;
    const Eigen::Vector2d qp(p.dot(u), p.dot(v));
    const double r = (qp - centre).norm();
    if (r > R + params.margin_m && r < 3 * R && p.dot(n) > 0 && p.dot(n) < top - params.rim_margin_m) {
      ++result.points;
      ++result.nearby_points;
      sum += point.cast<double>();
      sum2 += qp;
    }
  }
  if (result.points < params.min_points) {
    result.reason = "not visible";
    return result;
  }
  result.visible = true;
  result.position = sum / result.points;
  const Eigen::Vector2d d = (sum2 / result.points - centre).normalized();
  result.direction = (d.x() * u + d.y() * v).normalized();
  return result;
}

double angle_about(const Vector3& direction, const Vector3& axis, const Vector3& reference) {
  const Vector3 a = axis.normalized();
  Vector3 e1 = reference - reference.dot(a) * a;
  if (e1.norm() < 1e-9) e1 = a.unitOrthogonal();
  e1.normalize();
  const Vector3 e2 = a.cross(e1);
  return std::atan2(direction.dot(e2), direction.dot(e1));
}

}  // namespace proxfusion::perception
