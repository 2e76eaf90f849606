#include "proxfusion/calibration/correction.h"

#include <gtest/gtest.h>

#include <random>

namespace proxfusion::calibration {
namespace {

// Cubes on a table in base; the camera sees them through a wrong extrinsic X_raw = E * X_true.
struct CubeLayout {
  Isometry3 X_BaseCamera_true = make_pose_rpy(Vector3(1.25, 0.0, 0.65), -2.2, 0.0, 1.57);
  Isometry3 error;
  std::vector<Vector3> cubes;
  explicit CubeLayout(const Isometry3& e, int n = 5, uint32_t seed = 1) : error(e) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> x(0.42, 0.74), y(-0.24, 0.24);
    for (int i = 0; i < n; ++i) cubes.emplace_back(x(rng), y(rng), 0.0125);
  }
  Isometry3 raw() const { return error * X_BaseCamera_true; }
  std::vector<CentroidPair> pairs(double noise_m, uint32_t seed = 2) const {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, noise_m);
    std::vector<CentroidPair> out;
    for (size_t i = 0; i < cubes.size(); ++i) {
      CentroidPair p;
      p.object_id = "cube_" + std::to_string(i);
      p.p_CameraObject = X_BaseCamera_true.inverse() * cubes[i] + Vector3(n(rng), n(rng), n(rng));
      p.p_BaseObject = cubes[i] + Vector3(n(rng), n(rng), n(rng));
      out.push_back(p);
    }
    return out;
  }
};

TEST(Correction, KnownRigidTransformIsRecoveredFromNoisyPairs) {
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    const Isometry3 error = make_pose_rpy(Vector3(0.02, -0.03, 0.01), 0.05, -0.04, 0.26);  // up to 15 degrees
    const CubeLayout s(error, 5, seed);
    const Correction c = compute_correction(s.pairs(0.001, seed), s.raw());
    ASSERT_EQ(c.type, UpdateType::kRigidTransformation);
    const Isometry3 corrected = c.T * s.raw();
    // 1 mm of noise per axis on both sides of every pair (|noise| ~ 1.7 mm a point): the
    // corrected camera maps every cube to within 5 mm of the truth, down from ~3 cm.
    for (const Vector3& cube : s.cubes) {
      EXPECT_LT((corrected * (s.X_BaseCamera_true.inverse() * cube) - cube).norm(), 0.005) << "seed " << seed;
      EXPECT_GT((s.raw() * (s.X_BaseCamera_true.inverse() * cube) - cube).norm(), 0.02);
    }
    EXPECT_LT(c.rms_residual, 0.005);
  }
}

TEST(Correction, NoiseFreePairsGiveTheExactInverseOfTheError) {
  const Isometry3 error = make_pose_rpy(Vector3(0.01, 0.02, -0.01), 0.1, 0.2, -0.3);
  const CubeLayout s(error, 4);
  const Correction c = compute_correction(s.pairs(0.0), s.raw());
  EXPECT_TRUE((c.T * error).isApprox(Isometry3::Identity(), 1e-9));
  EXPECT_NEAR(c.rms_residual, 0.0, 1e-9);
}

TEST(Correction, FewerThanThreePairsGiveTranslations) {
  const CubeLayout s(make_pose_rpy(Vector3(0.03, 0.0, 0.0), 0, 0, 0), 2);
  auto pairs = s.pairs(0.0);
  const Correction one = compute_correction({pairs[0]}, s.raw());
  EXPECT_EQ(one.type, UpdateType::kTranslation);
  EXPECT_TRUE(one.T.linear().isIdentity(1e-12));
  EXPECT_NEAR(one.T.translation().x(), -0.03, 1e-9);
  const Correction two = compute_correction(pairs, s.raw());
  EXPECT_EQ(two.type, UpdateType::kAveragedTranslation);
  EXPECT_NEAR(two.T.translation().x(), -0.03, 1e-9);
  EXPECT_EQ(compute_correction({}, s.raw()).type, UpdateType::kNone);
}

// Coplanar points (the cubes all stand on the table) are where a plain SVD solution can come out
// as a reflection; the correction must still be a rotation.
TEST(Correction, ReflectionCaseYieldsAProperRotation) {
  std::vector<Vector3> a = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  // b is a mirrored through the plane z = 0 and then rotated: the best orthogonal map is a
  // reflection; the best rotation is what must be returned.
  std::vector<Vector3> b;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Vector3::UnitZ()).toRotationMatrix();
  for (const auto& p : a) b.push_back(R * Vector3(p.x(), -p.y(), 0.0));
  const Isometry3 T = fit_rigid_transform(a, b);
  EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-9);
  EXPECT_TRUE((T.linear() * T.linear().transpose()).isIdentity(1e-9));
  // Against noisy coplanar cubes the fit stays a rotation too.
  const CubeLayout s(make_pose_rpy(Vector3(0.02, 0.01, 0.0), 0.0, 0.0, 0.1), 6);
  const Correction c = compute_correction(s.pairs(0.002), s.raw());
  EXPECT_NEAR(c.T.linear().determinant(), 1.0, 1e-9);
}

TEST(Correction, CoincidentCentroidsAreDegenerate) {
  const CubeLayout s(make_pose_rpy(Vector3(0.02, 0, 0), 0, 0, 0.05), 1);
  auto pairs = s.pairs(0.0);
  pairs.push_back(pairs[0]);
  pairs.push_back(pairs[0]);
  const Correction c = compute_correction(pairs, s.raw());
  EXPECT_TRUE(c.degenerate);
  EXPECT_EQ(c.type, UpdateType::kAveragedTranslation);
  EXPECT_NE(c.message.find("coincide"), std::string::npos);
}

TEST(Correction, CollinearCentroidsAreDegenerate) {
  CubeLayout s(make_pose_rpy(Vector3(0.02, 0, 0), 0, 0, 0.05), 0);
  s.cubes = {{0.45, -0.2, 0.0125}, {0.55, 0.0, 0.0125}, {0.65, 0.2, 0.0125}, {0.60, 0.1, 0.0125}};
  const Correction c = compute_correction(s.pairs(0.0), s.raw());
  EXPECT_TRUE(c.degenerate);
  EXPECT_NE(c.message.find("collinear"), std::string::npos);
  EXPECT_EQ(c.type, UpdateType::kAveragedTranslation);
}

TEST(Correction, ResidualsArePerPair) {
  const CubeLayout s(make_pose_rpy(Vector3(0.02, 0, 0), 0, 0, 0.05), 5);
  auto pairs = s.pairs(0.0);
  pairs[2].p_BaseObject += Vector3(0.02, 0, 0);  // one touch 2 cm off
  const Correction c = compute_correction(pairs, s.raw());
  ASSERT_EQ(c.residuals.size(), 5u);
  EXPECT_GT(c.residuals[2], c.residuals[0]);
}

TEST(Spread, MeasuresLineDistanceAndExtent) {
  const SpreadMeasures line = measure_spread({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}});
  EXPECT_NEAR(line.line_rms, 0.0, 1e-12);
  EXPECT_NEAR(line.spread, 1.0, 1e-12);
  const SpreadMeasures square = measure_spread({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}});
  EXPECT_GT(square.line_rms, 0.4);
}

}  // namespace
// The camera scale: a camera whose published focal length is off sees the table's x and y
// scaled by 1 / m about its optical axis, which no rigid correction undoes.
struct ScaledCamera {
  CubeLayout layout;
  double m_true;                  // published fx / true fx: what the fit should find
  std::vector<Vector3> held_out;  // cubes elsewhere on the table, never touched
  ScaledCamera(const Isometry3& error, double m, int touched, uint32_t seed) : layout(error, touched, seed), m_true(m) {
    std::mt19937 rng(seed + 1000);
    std::uniform_real_distribution<double> x(0.42, 0.74), y(-0.24, 0.24);
    for (int i = 0; i < 20; ++i) held_out.emplace_back(x(rng), y(rng), 0.0125);
  }
  // What the camera reports for a base-frame point (no noise).
  Vector3 seen(const Vector3& p_Base) const {
    return scale_camera_xy(layout.X_BaseCamera_true.inverse() * p_Base, 1.0 / m_true);
  }
  std::vector<CentroidPair> pairs(double noise_m, uint32_t seed) const {
    std::vector<CentroidPair> out = layout.pairs(noise_m, seed);
    for (size_t i = 0; i < out.size(); ++i) {
      const Vector3 noise = out[i].p_CameraObject - layout.X_BaseCamera_true.inverse() * layout.cubes[i];
      out[i].p_CameraObject = seen(layout.cubes[i]) + noise;
    }
    return out;
  }
  // Mean distance of the held-out cubes from where the correction puts them (m).
  double held_out_error(const Correction& c) const {
    double sum = 0.0;
    for (const Vector3& cube : held_out) {
      sum += (c.T * (layout.raw() * scale_camera_xy(seen(cube), c.camera_xy_scale)) - cube).norm();
    }
    return sum / static_cast<double>(held_out.size());
  }
};

CorrectionOptions with_camera_scale(uint32_t min_pairs) {
  CorrectionOptions o;
  o.camera_scale_min_pairs = min_pairs;
  return o;
}

TEST(CameraScale, NoiseFreePairsGiveTheScaleAndTheExtrinsicsBack) {
  const Isometry3 error = make_pose_rpy(Vector3(0.02, -0.01, 0.015), 0.03, -0.02, 0.1);
  CorrectionOptions no_prior = with_camera_scale(3);
  no_prior.camera_scale_sigma = 100.0;
  for (double m : {0.97, 1.0, 1.015, 1.04}) {
    const ScaledCamera s(error, m, 5, 3);
    const Correction c = compute_correction(s.pairs(0.0, 4), s.layout.raw(), no_prior);
    ASSERT_EQ(c.type, UpdateType::kRigidAndCameraScale);
    EXPECT_NEAR(c.camera_xy_scale, m, 1e-6) << m;
    EXPECT_TRUE((c.T * s.layout.raw()).isApprox(s.layout.X_BaseCamera_true, 1e-6)) << m;
    EXPECT_LT(c.rms_residual, 1e-6) << m;
    EXPECT_LT(s.held_out_error(c), 1e-6) << m;
    // With the prior (sd 2 %) and pairs weighed as 2 mm apart, five cubes within 0.25 m give the
    // scale about 70 % of the way from 1 (28 % pulled back here): the prior costs a part of a
    // true error and keeps noise from being taken for one. Never past 1, never past m.
    const Correction pulled = compute_correction(s.pairs(0.0, 4), s.layout.raw(), with_camera_scale(3));
    EXPECT_LE(std::abs(pulled.camera_xy_scale - 1.0), std::abs(m - 1.0) + 1e-9) << m;
    EXPECT_NEAR(pulled.camera_xy_scale, m, 0.35 * std::abs(m - 1.0) + 1e-9) << m;
    if (m != 1.0) {
      EXPECT_GT((pulled.camera_xy_scale - 1.0) / (m - 1.0), 0.0) << m;
    }
  }
}

// Fitted to noisy touches, does the scale help the cubes it was not fitted to? Over 100
// layouts, with 1 mm of noise per axis on each side of a pair (as the corrections above).
struct HeldOut {
  double rigid = 0.0, scaled = 0.0, scale_error = 0.0;  // means over the layouts (m, m, 1)
};
HeldOut compare_on_held_out_cubes(double m_true, int touched, double noise_m) {
  const Isometry3 error = make_pose_rpy(Vector3(0.02, -0.03, 0.01), 0.05, -0.04, 0.26);
  HeldOut h;
  constexpr int kLayouts = 100;
  for (uint32_t seed = 1; seed <= kLayouts; ++seed) {
    const ScaledCamera s(error, m_true, touched, seed);
    const auto pairs = s.pairs(noise_m, seed + 500);
    const Correction rigid = compute_correction(pairs, s.layout.raw());
    const Correction scaled = compute_correction(pairs, s.layout.raw(), with_camera_scale(3));
    h.rigid += s.held_out_error(rigid) / kLayouts;
    h.scaled += s.held_out_error(scaled) / kLayouts;
    h.scale_error += std::abs(scaled.camera_xy_scale - m_true) / kLayouts;
  }
  return h;
}

// With three pairs the rotation itself is poorly known (held-out cubes ~1 cm off at this noise,
// either way), so the shipped config fits the scale from four on; these hold for four and five.
TEST(CameraScale, WithAFocalErrorItPlacesTheCubesNotTouchedBetter) {
  for (int touched : {4, 5}) {
    const HeldOut h = compare_on_held_out_cubes(1.0 / 1.015, touched, 0.001);
    std::printf(
        "focal 1.5 %% off, %d touched: held-out cubes %.2f mm rigid, %.2f mm with the scale; scale off by %.4f\n",
        touched, 1000 * h.rigid, 1000 * h.scaled, h.scale_error);
    EXPECT_LT(h.scaled, 0.85 * h.rigid) << touched;
    EXPECT_LT(h.scale_error, 0.01) << touched;
  }
}

TEST(CameraScale, WithExactIntrinsicsItCostsLittle) {
  for (int touched : {4, 5}) {
    const HeldOut h = compare_on_held_out_cubes(1.0, touched, 0.001);
    std::printf("exact focal, %d touched: held-out cubes %.2f mm rigid, %.2f mm with the scale; scale off by %.4f\n",
                touched, 1000 * h.rigid, 1000 * h.scaled, h.scale_error);
    EXPECT_LT(h.scaled, 1.15 * h.rigid) << touched;
  }
}

TEST(CameraScale, FittedOnlyFromTheConfiguredNumberOfPairs) {
  const ScaledCamera s(make_pose_rpy(Vector3(0.01, 0.0, 0.0), 0.0, 0.0, 0.05), 1.02, 5, 7);
  const auto pairs = s.pairs(0.0, 8);
  const std::vector<CentroidPair> four(pairs.begin(), pairs.begin() + 4);
  const std::vector<CentroidPair> three(pairs.begin(), pairs.begin() + 3);
  EXPECT_EQ(compute_correction(three, s.layout.raw(), with_camera_scale(4)).type, UpdateType::kRigidTransformation);
  EXPECT_EQ(compute_correction(three, s.layout.raw(), with_camera_scale(4)).camera_xy_scale, 1.0);
  EXPECT_EQ(compute_correction(four, s.layout.raw(), with_camera_scale(4)).type, UpdateType::kRigidAndCameraScale);
  EXPECT_EQ(compute_correction(pairs, s.layout.raw(), with_camera_scale(0)).type, UpdateType::kRigidTransformation);
  // Fewer than three pairs, or a degenerate set, never fit a scale.
  const std::vector<CentroidPair> two(pairs.begin(), pairs.begin() + 2);
  EXPECT_EQ(compute_correction(two, s.layout.raw(), with_camera_scale(1)).type, UpdateType::kAveragedTranslation);
  std::vector<CentroidPair> coincident(4, pairs[0]);
  const Correction c = compute_correction(coincident, s.layout.raw(), with_camera_scale(3));
  EXPECT_TRUE(c.degenerate);
  EXPECT_EQ(c.camera_xy_scale, 1.0);
}

TEST(CameraScale, ThePriorHoldsTheScaleWhenThePairsCannotTellIt) {
  // Three cubes close together near the optical axis say almost nothing about the scale.
  const Isometry3 error = make_pose_rpy(Vector3(0.01, 0.0, 0.0), 0.0, 0.0, 0.05);
  ScaledCamera s(error, 1.05, 3, 9);
  const Vector3 axis = s.layout.X_BaseCamera_true * Vector3(0, 0, 1.0);  // a point on the optical axis
  s.layout.cubes = {axis + Vector3(0.0, 0.0, 0.0), axis + Vector3(0.03, 0.0, 0.0), axis + Vector3(0.0, 0.03, 0.0)};
  CorrectionOptions o = with_camera_scale(3);
  o.pair_sigma = 0.01;  // pairs this noisy weigh little against the prior
  const Correction c = compute_correction(s.pairs(0.0, 10), s.layout.raw(), o);
  ASSERT_EQ(c.type, UpdateType::kRigidAndCameraScale);
  EXPECT_LT(std::abs(c.camera_xy_scale - 1.0), 0.02);
}

}  // namespace proxfusion::calibration

#include "calibration.pb.h"

namespace proxfusion::calibration {
namespace {

// The schema holds the defaults a service runs with; the struct's must be the same.
TEST(CorrectionOptions, TheStructsDefaultsAreTheSchemas) {
  const pb::CorrectionSettings schema;
  const CorrectionOptions code;
  EXPECT_EQ(code.min_spread, schema.min_spread());
  EXPECT_EQ(code.collinear_tolerance, schema.collinear_tolerance());
  EXPECT_EQ(code.camera_scale_min_pairs, schema.camera_scale_min_pairs());
  EXPECT_EQ(code.camera_scale_sigma, schema.camera_scale_sigma());
  EXPECT_EQ(code.pair_sigma, schema.pair_sigma());
  EXPECT_EQ(code.max_camera_scale_change, schema.max_camera_scale_change());
}

}  // namespace
}  // namespace proxfusion::calibration
