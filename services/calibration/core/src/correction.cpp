#include "proxfusion/calibration/correction.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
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
    } else {
      c.type = UpdateType::kRigidTransformation;
      c.T = fit_rigid_transform(vision, touch);
    }
  }
  double sum_sq = 0.0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const double r = (c.T * vision[i] - touch[i]).norm();
    c.residuals.push_back(r);
    sum_sq += r * r;
  }
  c.rms_residual = std::sqrt(sum_sq / static_cast<double>(pairs.size()));
  return c;
}

}  // namespace proxfusion::calibration
