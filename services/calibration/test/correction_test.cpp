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
}

}  // namespace
}  // namespace proxfusion::calibration
