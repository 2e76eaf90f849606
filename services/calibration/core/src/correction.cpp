#include "proxfusion/calibration/correction.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace proxfusion::calibration {

const char* to_string(UpdateType type) {
  switch (type) {
    case UpdateType::kNone:
      return "none";
    case UpdateType::kTranslation:
      return "translation";
    case UpdateType::kAveragedTranslation:
      return "averaged translation";
    case UpdateType::kRigidTransformation:
      return "rigid transformation";
    case UpdateType::kRigidAndCameraScale:
      return "rigid + camera scale";
  }
  return "unknown";
}

Isometry3 fit_rigid_transform(const std::vector<Vector3>& a, const std::vector<Vector3>& b) {
  const size_t n = a.size();
  Vector3 mean_a = Vector3::Zero(), mean_b = Vector3::Zero();
  for (size_t i = 0; i < n; ++i) {
    mean_a += a[i];
    mean_b += b[i];
  }
  mean_a /= static_cast<double>(n);
  mean_b /= static_cast<double>(n);
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < n; ++i) H += (a[i] - mean_a) * (b[i] - mean_b).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  // R = V diag(1, 1, d) U^T with d = sign(det(V U^T)): without d, coplanar or noisy sets can give
  // a reflection (det = -1), which is no rigid motion.
  const double d = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d D = Eigen::Vector3d(1.0, 1.0, d).asDiagonal();
  Isometry3 T = Isometry3::Identity();
  T.linear() = svd.matrixV() * D * svd.matrixU().transpose();
  T.translation() = mean_b - T.linear() * mean_a;
  return T;
}

ScaledFit fit_rigid_and_camera_scale(const std::vector<Vector3>& p_Camera, const std::vector<Vector3>& p_Base,
                                     const Isometry3& X_BaseCamera_raw, const CorrectionOptions& options) {
  std::vector<Vector3> scaled(p_Camera.size());
  // The MAP objective at scale m, with T the best rigid transform for that m.
  const auto evaluate = [&](double m, Isometry3* T) {
    for (size_t i = 0; i < p_Camera.size(); ++i) scaled[i] = X_BaseCamera_raw * scale_camera_xy(p_Camera[i], m);
    *T = fit_rigid_transform(scaled, p_Base);
    double sum_sq = 0.0;
    for (size_t i = 0; i < p_Camera.size(); ++i) sum_sq += (*T * scaled[i] - p_Base[i]).squaredNorm();
    const double prior = (m - 1.0) / options.camera_scale_sigma;
    return sum_sq / (options.pair_sigma * options.pair_sigma) + prior * prior;
  };
  // A grid first (the objective need not be convex far from the answer), then golden section
  // in the grid cells either side of its best point.
  const double half = options.max_camera_scale_change;
  constexpr int kSteps = 40;
  Isometry3 T;
  double best_m = 1.0, best_cost = evaluate(1.0, &T);
  for (int i = 0; i <= kSteps; ++i) {
    const double m = 1.0 - half + 2.0 * half * i / kSteps;
    const double cost = evaluate(m, &T);
    if (cost < best_cost) {
      best_cost = cost;
      best_m = m;
    }
  }
  const double cell = 2.0 * half / kSteps;
  double lo = std::max(best_m - cell, 1.0 - half), hi = std::min(best_m + cell, 1.0 + half);
  const double golden = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = hi - golden * (hi - lo), x2 = lo + golden * (hi - lo);
  double f1 = evaluate(x1, &T), f2 = evaluate(x2, &T);
  while (hi - lo > 1e-7) {  // scale resolution; 1e-7 of a 1 m lever is 0.1 um
    if (f1 < f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - golden * (hi - lo);
      f1 = evaluate(x1, &T);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + golden * (hi - lo);
      f2 = evaluate(x2, &T);
    }
  }
  ScaledFit fit;
  fit.camera_xy_scale = 0.5 * (lo + hi);
  if (evaluate(fit.camera_xy_scale, &fit.T) > best_cost) {  // never worse than the grid's best
    fit.camera_xy_scale = best_m;
    evaluate(best_m, &fit.T);
  }
  return fit;
}

SpreadMeasures measure_spread(const std::vector<Vector3>& points) {
  SpreadMeasures m;
  if (points.empty()) return m;
  Vector3 mean = Vector3::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : points) {
    scatter += (p - mean) * (p - mean).transpose();
    m.spread = std::max(m.spread, (p - mean).norm());
  }
  // Squared distances from the principal line are the two smaller eigenvalues.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter);
  const Eigen::Vector3d eigenvalues = solver.eigenvalues();  // ascending
  m.line_rms = std::sqrt(std::max(0.0, eigenvalues(0) + eigenvalues(1)) / static_cast<double>(points.size()));
  return m;
}

Correction compute_correction(const std::vector<CentroidPair>& pairs, const Isometry3& X_BaseCamera_raw,
                              const CorrectionOptions& options) {
  Correction c;
  if (pairs.empty()) return c;
  std::vector<Vector3> vision, touch;  // both in base, vision through the raw extrinsics
  for (const auto& pair : pairs) {
    vision.push_back(X_BaseCamera_raw * pair.p_CameraObject);
    touch.push_back(pair.p_BaseObject);
  }
  const auto average_translation = [&] {
    Vector3 t = Vector3::Zero();
    for (size_t i = 0; i < pairs.size(); ++i) t += touch[i] - vision[i];
    c.T = Isometry3::Identity();
    c.T.translation() = t / static_cast<double>(pairs.size());
  };
  // The vision centroids through the raw extrinsics and the fitted camera scale (1 unless fitted).
  const auto through_correction = [&](size_t i) {
    return c.T * (X_BaseCamera_raw * scale_camera_xy(pairs[i].p_CameraObject, c.camera_xy_scale));
  };
  if (pairs.size() == 1) {
    c.type = UpdateType::kTranslation;
    average_translation();
  } else if (pairs.size() == 2) {
    c.type = UpdateType::kAveragedTranslation;
    average_translation();
  } else {
    const SpreadMeasures v = measure_spread(vision), t = measure_spread(touch);
    if (std::min(v.spread, t.spread) < options.min_spread) {
      c.degenerate = true;
      c.message = "centroids coincide (spread " + std::to_string(std::min(v.spread, t.spread)) + " m)";
    } else if (std::min(v.line_rms, t.line_rms) < options.collinear_tolerance) {
      c.degenerate = true;
      c.message = "centroids are collinear (" + std::to_string(std::min(v.line_rms, t.line_rms)) +
                  " m RMS from a line): the rotation about that line is unknown";
    }
    if (c.degenerate) {
      c.type = UpdateType::kAveragedTranslation;
      average_translation();
    } else if (options.camera_scale_min_pairs > 0 && pairs.size() >= options.camera_scale_min_pairs) {
      std::vector<Vector3> camera;
      for (const auto& pair : pairs) camera.push_back(pair.p_CameraObject);
      const ScaledFit fit = fit_rigid_and_camera_scale(camera, touch, X_BaseCamera_raw, options);
      c.type = UpdateType::kRigidAndCameraScale;
      c.T = fit.T;
      c.camera_xy_scale = fit.camera_xy_scale;
    } else {
      c.type = UpdateType::kRigidTransformation;
      c.T = fit_rigid_transform(vision, touch);
    }
  }
  double sum_sq = 0.0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const double r = (through_correction(i) - touch[i]).norm();
    c.residuals.push_back(r);
    sum_sq += r * r;
  }
  c.rms_residual = std::sqrt(sum_sq / static_cast<double>(pairs.size()));
  return c;
}

}  // namespace proxfusion::calibration
