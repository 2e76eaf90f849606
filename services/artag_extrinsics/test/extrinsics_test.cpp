// The estimator without DDS: the window's robust mean, pairing with the wrist pose at the image's
// stamp, each kind of unusable input counted, and X_BaseCamera against a known truth with the
// nominal mounting right and wrong.
#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "proxfusion/artag_extrinsics/testing/cases.h"

namespace proxfusion::artag_extrinsics {
namespace {

using testing::ExtrinsicsCase;
using testing::ExtrinsicsOutcome;

constexpr double kDeg = M_PI / 180.0;

FrameEstimate frame_at(StampNs stamp, const Vector3& p, double yaw = 0.0) {
  FrameEstimate f;
  f.stamp = stamp;
  f.X_BaseCamera = make_pose_rpy(p, 0.0, 0.0, yaw);
  f.reprojection_error_px = 0.3;
  return f;  // no corners: the window gives its robust mean
}

// ---------------------------------------------------------------------------- window

TEST(ExtrinsicsWindow, GivesNothingBeforeMinFramesThenTheMean) {
  WindowSettings s;
  s.min_frames = 5;
  ExtrinsicsWindow window(s);
  for (int i = 0; i < 4; ++i) window.add(frame_at(i, Vector3(1.0 + 0.001 * i, 0.0, 0.0)));
  EXPECT_EQ(window.estimate().status, ExtrinsicsWindow::Status::kTooFewFrames);
  window.add(frame_at(4, Vector3(1.004, 0.0, 0.0)));
  const auto result = window.estimate();
  ASSERT_EQ(result.status, ExtrinsicsWindow::Status::kOk);
  EXPECT_NEAR(result.estimate.X_BaseCamera.translation().x(), 1.002, 1e-9);
  EXPECT_EQ(result.estimate.frames_used, 5u);
  EXPECT_EQ(result.estimate.stamp, 4);
  EXPECT_NEAR(result.estimate.reprojection_error_px, 0.3, 1e-12);
  EXPECT_NEAR(result.estimate.translation_spread_m, std::sqrt((4 + 1 + 0 + 1 + 4) / 5.0) * 0.001, 1e-9);
}

TEST(ExtrinsicsWindow, RejectsOutliersInTranslationAndInRotation) {
  WindowSettings s;
  s.min_frames = 5;
  ExtrinsicsWindow window(s);
  for (int i = 0; i < 20; ++i) window.add(frame_at(i, Vector3(1.0 + 0.0005 * (i % 5), 2.0, 0.5), 0.001 * (i % 3)));
  window.add(frame_at(20, Vector3(1.15, 2.0, 0.5)));              // 15 cm off
  window.add(frame_at(21, Vector3(1.0, 2.0, 0.5), 20.0 * kDeg));  // a flipped-pose-like rotation
  const auto result = window.estimate();
  ASSERT_EQ(result.status, ExtrinsicsWindow::Status::kOk);
  EXPECT_EQ(result.estimate.frames_used, 20u);
  EXPECT_EQ(result.estimate.frames_rejected, 2u);
  EXPECT_NEAR(result.estimate.X_BaseCamera.translation().x(), 1.001, 1e-6);
  EXPECT_LT(rotation_angle_between(result.estimate.X_BaseCamera.linear(), Eigen::Matrix3d::Identity()), 0.002);
}

TEST(ExtrinsicsWindow, KeepsOnlyTheMostRecentFrames) {
  WindowSettings s;
  s.size = 10;
  s.min_frames = 10;
  ExtrinsicsWindow window(s);
  for (int i = 0; i < 10; ++i) window.add(frame_at(i, Vector3(0.0, 0.0, 0.0)));
  for (int i = 10; i < 20; ++i) window.add(frame_at(i, Vector3(0.5, 0.0, 0.0)));  // the camera was moved
  EXPECT_EQ(window.size(), 10u);
  EXPECT_NEAR(window.estimate().estimate.X_BaseCamera.translation().x(), 0.5, 1e-12);
}

TEST(ExtrinsicsWindow, AWidelySpreadWindowIsNotAnEstimate) {
  WindowSettings s;
  s.min_frames = 5;
  s.outlier_floor_translation_m = 1.0;  // nothing is an outlier; the spread alone decides
  s.max_translation_spread_m = 0.01;
  ExtrinsicsWindow window(s);
  for (int i = 0; i < 10; ++i) window.add(frame_at(i, Vector3(0.05 * (i % 2), 0.0, 0.0)));
  EXPECT_EQ(window.estimate().status, ExtrinsicsWindow::Status::kTooSpread);
}

// ---------------------------------------------------------------------------- wrist history

TEST(WristPoseHistory, InterpolatesAtTheImageStampNotTheLatest) {
  WristPoseHistory history(100'000'000);
  Isometry3 X;
  EXPECT_EQ(history.lookup(5, &X), WristPoseHistory::Lookup::kMissing);
  history.insert(1'000'000'000, make_pose_rpy(Vector3(0.0, 0.0, 0.0), 0, 0, 0));
  history.insert(1'010'000'000, make_pose_rpy(Vector3(0.01, 0.0, 0.0), 0, 0, 0));
  history.insert(1'020'000'000, make_pose_rpy(Vector3(0.05, 0.0, 0.0), 0, 0, 0));
  ASSERT_EQ(history.lookup(1'005'000'000, &X), WristPoseHistory::Lookup::kOk);
  EXPECT_NEAR(X.translation().x(), 0.005, 1e-12);
  EXPECT_EQ(history.lookup(1'030'000'000, &X), WristPoseHistory::Lookup::kNotYet);
  EXPECT_EQ(history.lookup(900'000'000, &X), WristPoseHistory::Lookup::kStale);
}

TEST(WristPoseHistory, AGapWiderThanMaxGapIsStale) {
  WristPoseHistory history(50'000'000);
  history.insert(0, Isometry3::Identity());
  history.insert(200'000'000, Isometry3::Identity());  // the arm stream stalled for 200 ms
  Isometry3 X;
  EXPECT_EQ(history.lookup(100'000'000, &X), WristPoseHistory::Lookup::kStale);
}

TEST(WristPoseHistory, OutOfOrderStatesAreDroppedAndAClockRestartStartsAgain) {
  WristPoseHistory history(100'000'000);
  EXPECT_EQ(history.insert(5 * kNsPerSecond, Isometry3::Identity()), WristPoseHistory::Insert::kOk);
  EXPECT_EQ(history.insert(5 * kNsPerSecond - 1000, Isometry3::Identity()), WristPoseHistory::Insert::kOutOfOrder);
  EXPECT_EQ(history.insert(kNsPerSecond, Isometry3::Identity()), WristPoseHistory::Insert::kTimeReset);
  EXPECT_EQ(history.newest(), kNsPerSecond);
}

// ---------------------------------------------------------------------------- estimator

struct Scene {
  ExtrinsicsCase c = testing::synthetic_extrinsics_case("scene", testing::default_nominal_mounting(),
                                                        testing::default_nominal_mounting(), 12, 3);
  Diagnostics diagnostics;
  EstimatorSettings settings() const {
    EstimatorSettings s;
    s.X_WristTag = c.X_WristTag_nominal;
    s.window.min_frames = 10;
    return s;
  }
  static cv::Mat gray(const cv::Mat& rgb) {
    cv::Mat g;
    cv::cvtColor(rgb, g, cv::COLOR_RGB2GRAY);
    return g;
  }
};

TEST(ExtrinsicsEstimator, NoTagInViewIsCountedAndGivesNoEstimate) {
  Scene scene;
  ExtrinsicsEstimator estimator(scene.settings(), scene.diagnostics);
  estimator.add_wrist_pose(0, Isometry3::Identity());
  estimator.process_image(0, cv::Mat(480, 640, CV_8UC1, cv::Scalar(120)), scene.c.camera);
  EXPECT_EQ(scene.diagnostics.value("tags/none_in_view"), 1u);
  EXPECT_FALSE(estimator.estimate().has_value());
}

TEST(ExtrinsicsEstimator, AnotherTagBesideOursIsCountedAndOursIsStillUsed) {
  Scene scene;
  ExtrinsicsEstimator estimator(scene.settings(), scene.diagnostics);
  const auto& f = scene.c.frames[0];
  cv::Mat rgb = f.color.clone();
  testing::TagTarget other;
  other.id = 7;
  Isometry3 X = Isometry3::Identity();
  X.linear() = Eigen::AngleAxisd(M_PI, Vector3::UnitX()).toRotationMatrix();
  X.translation() = Vector3(-0.25, -0.15, 1.0);
  testing::draw_tag(rgb, other, X, scene.c.camera);
  estimator.add_wrist_pose(f.stamp - 1000, f.X_BaseWrist);
  estimator.add_wrist_pose(f.stamp + 1000, f.X_BaseWrist);
  const auto detections = estimator.process_image(f.stamp, Scene::gray(rgb), scene.c.camera);
  EXPECT_EQ(detections.size(), 2u);
  EXPECT_EQ(scene.diagnostics.value("tags/several_in_view"), 1u);
  EXPECT_EQ(scene.diagnostics.value("frames/used"), 1u);
}

TEST(ExtrinsicsEstimator, OurIdSeenTwiceIsAmbiguousAndNotUsed) {
  Scene scene;
  ExtrinsicsEstimator estimator(scene.settings(), scene.diagnostics);
  const auto& f = scene.c.frames[0];
  cv::Mat rgb = f.color.clone();
  Isometry3 X = Isometry3::Identity();
  X.linear() = Eigen::AngleAxisd(M_PI, Vector3::UnitX()).toRotationMatrix();
  X.translation() = Vector3(-0.25, -0.15, 1.0);
  testing::draw_tag(rgb, testing::TagTarget{}, X, scene.c.camera);
  estimator.add_wrist_pose(f.stamp - 1000, f.X_BaseWrist);
  estimator.add_wrist_pose(f.stamp + 1000, f.X_BaseWrist);
  estimator.process_image(f.stamp, Scene::gray(rgb), scene.c.camera);
  EXPECT_EQ(scene.diagnostics.value("tags/duplicate_id"), 1u);
  EXPECT_EQ(scene.diagnostics.value("frames/used"), 0u);
}

TEST(ExtrinsicsEstimator, ATagAtAGrazingAngleIsCountedAndNotUsed) {
  Scene scene;
  ExtrinsicsEstimator estimator(scene.settings(), scene.diagnostics);
  // 75 degrees from facing the camera, large enough to be detected at 0.4 m.
  Isometry3 X = Isometry3::Identity();
  X.linear() = Eigen::AngleAxisd(M_PI, Vector3::UnitX()).toRotationMatrix() *
               Eigen::AngleAxisd(75.0 * kDeg, Vector3::UnitY()).toRotationMatrix();
  X.translation() = Vector3(0.0, 0.0, 0.4);
  testing::TagTarget tag;
  tag.tag_size = 0.06;
  const cv::Mat rgb = testing::render_tag(tag, X, scene.c.camera);
  estimator.add_wrist_pose(0, Isometry3::Identity());
  const auto detections = estimator.process_image(0, Scene::gray(rgb), scene.c.camera);
  ASSERT_EQ(detections.size(), 1u) << "the grazing tag must at least be detected for this test to mean anything";
  EXPECT_GT(detections[0].pose.view_angle, 65.0 * kDeg);
  EXPECT_EQ(scene.diagnostics.value("tags/grazing_angle"), 1u);
  EXPECT_EQ(scene.diagnostics.value("frames/used"), 0u);
}

TEST(ExtrinsicsEstimator, AnImageWaitsForTheArmStateOfItsStampAndUsesThatOne) {
  Scene scene;
  ExtrinsicsEstimator estimator(scene.settings(), scene.diagnostics);
  const auto& f = scene.c.frames[0];
  estimator.add_wrist_pose(f.stamp - 5'000'000, f.X_BaseWrist);
  estimator.process_image(f.stamp, Scene::gray(f.color), scene.c.camera);  // its state has not arrived
  EXPECT_EQ(scene.diagnostics.value("frames/used"), 0u);
  // The next state brackets the stamp; a later, different wrist pose must not be what is used.
  estimator.add_wrist_pose(f.stamp + 5'000'000, f.X_BaseWrist);
  EXPECT_EQ(scene.diagnostics.value("frames/used"), 1u);
  EXPECT_EQ(scene.diagnostics.value("arm_state/stale"), 0u);
}

TEST(ExtrinsicsEstimator, StaleOrMissingArmStatesAreCountedAndTheLastEstimateStays) {
  Scene scene;
  ExtrinsicsEstimator estimator(scene.settings(), scene.diagnostics);
  const auto& f0 = scene.c.frames[0];
  estimator.process_image(f0.stamp, Scene::gray(f0.color), scene.c.camera);
  EXPECT_EQ(scene.diagnostics.value("arm_state/missing"), 1u);

  for (const auto& f : scene.c.frames) {
    estimator.add_wrist_pose(f.stamp - 5'000'000, f.X_BaseWrist);
    estimator.add_wrist_pose(f.stamp + 5'000'000, f.X_BaseWrist);
    estimator.process_image(f.stamp, Scene::gray(f.color), scene.c.camera);
  }
  ASSERT_TRUE(estimator.estimate().has_value());
  EXPECT_TRUE(estimator.take_update());
  const Isometry3 good = estimator.estimate()->X_BaseCamera;

  // The arm stream stops; images keep coming with newer stamps: they wait, then count as stale.
  const StampNs last = scene.c.frames.back().stamp;
  for (int i = 1; i <= 12; ++i) {
    estimator.process_image(last + i * 33'000'000, Scene::gray(scene.c.frames[0].color), scene.c.camera);
  }
  EXPECT_EQ(scene.diagnostics.value("arm_state/stale"), 12u - scene.settings().max_pending_observations);
  EXPECT_FALSE(estimator.take_update());
  EXPECT_TRUE(estimator.estimate()->X_BaseCamera.isApprox(good));
  // A state far past the waiting images, with a gap wider than max_gap: they are all stale.
  estimator.add_wrist_pose(last + 2 * kNsPerSecond, scene.c.frames[0].X_BaseWrist);
  EXPECT_EQ(scene.diagnostics.value("arm_state/stale"), 12u);
  EXPECT_TRUE(estimator.estimate()->X_BaseCamera.isApprox(good));
}

// ---------------------------------------------------------------------------- truth

void report(const char* label, const ExtrinsicsOutcome& o) {
  std::printf(
      "%s: %zu frames used, %zu rejected, reprojection %.2f px, spread %.1f mm / %.2f deg; error to truth %.1f mm / "
      "%.2f deg; to the mounting error's prediction %.1f mm / %.2f deg\n",
      label, o.estimate->frames_used, o.estimate->frames_rejected, o.estimate->reprojection_error_px,
      1000 * o.estimate->translation_spread_m, o.estimate->rotation_spread_rad / kDeg,
      1000 * o.error_to_truth.translation, o.error_to_truth.rotation / kDeg, 1000 * o.error_to_predicted.translation,
      o.error_to_predicted.rotation / kDeg);
}

TEST(ExtrinsicsTruth, WithTheNominalMountingRightTheCameraPoseErrorIsSmall) {
  const Isometry3 mount = testing::default_nominal_mounting();
  const ExtrinsicsCase c = testing::synthetic_extrinsics_case("nominal", mount, mount, 30, 21);
  Diagnostics diagnostics;
  EstimatorSettings settings;
  const ExtrinsicsOutcome o = testing::run_extrinsics_case(c, settings, diagnostics);
  ASSERT_TRUE(o.estimate.has_value());
  report("nominal mounting", o);
  EXPECT_TRUE(o.estimate->jointly_refined);
  EXPECT_LT(pose_difference(o.predicted, c.X_BaseCamera_true).translation, 1e-6);  // nothing to predict
  EXPECT_GE(o.estimate->frames_used, 20u);
  EXPECT_LT(o.error_to_truth.translation, 0.01);
  EXPECT_LT(o.error_to_truth.rotation, 0.5 * kDeg);
}

// The tag really sits 2 cm further along its own x and tilted 2 degrees about it compared with
// what the system is told.
Isometry3 mounting_off() {
  return testing::default_nominal_mounting() * make_pose_rpy(Vector3(0.02, 0.0, 0.0), 2.0 * kDeg, 0.0, 0.0);
}

void expect_as_designed(const ExtrinsicsCase& c, const ExtrinsicsOutcome& o, double min_designed_m) {
  const PoseDifference designed = pose_difference(o.predicted, c.X_BaseCamera_true);
  std::printf("  the mounting error alone moves the camera by %.1f mm / %.2f deg\n", 1000 * designed.translation,
              designed.rotation / kDeg);
  // The estimate is off from the truth by what the mounting error predicts, and close to that
  // prediction (the images' own error is small by comparison).
  EXPECT_GT(designed.translation, min_designed_m);
  EXPECT_NEAR(o.error_to_truth.translation, designed.translation, 0.01);
  EXPECT_NEAR(o.error_to_truth.rotation, designed.rotation, 0.5 * kDeg);
  EXPECT_LT(o.error_to_predicted.translation, 0.01);
  EXPECT_LT(o.error_to_predicted.rotation, 0.5 * kDeg);
}

TEST(ExtrinsicsTruth, AMountingErrorShowsUpInTheCameraPoseAsDesigned) {
  const ExtrinsicsCase c =
      testing::synthetic_extrinsics_case("mounting_off", mounting_off(), testing::default_nominal_mounting(), 30, 22);
  Diagnostics diagnostics;
  const ExtrinsicsOutcome o = testing::run_extrinsics_case(c, EstimatorSettings{}, diagnostics);
  ASSERT_TRUE(o.estimate.has_value());
  report("mounting off by 2 cm / 2 deg, joint refinement", o);
  expect_as_designed(c, o, 0.015);
}

TEST(ExtrinsicsTruth, WithoutJointRefinementTheTiltOfTheMountingIsMultipliedByTheDistance) {
  // Averaging per-frame estimates carries each frame's X_CameraTag rotation to the camera: the
  // 2 degree tilt alone moves a camera 1 m away by ~3.5 cm. (The joint fit mostly follows the
  // tag's position across wrist poses instead, see the test above.)
  const ExtrinsicsCase c = testing::synthetic_extrinsics_case("mounting_off_mean", mounting_off(),
                                                              testing::default_nominal_mounting(), 30, 22);
  Diagnostics diagnostics;
  EstimatorSettings settings;
  settings.window.joint_refinement = false;
  const ExtrinsicsOutcome o = testing::run_extrinsics_case(c, settings, diagnostics);
  ASSERT_TRUE(o.estimate.has_value());
  report("mounting off by 2 cm / 2 deg, mean of frames", o);
  EXPECT_FALSE(o.estimate->jointly_refined);
  expect_as_designed(c, o, 0.03);
}

TEST(ExtrinsicsTruth, WithoutJointRefinementAndNominalMountingTheErrorIsThePoseNoiseAveraged) {
  const Isometry3 mount = testing::default_nominal_mounting();
  const ExtrinsicsCase c = testing::synthetic_extrinsics_case("nominal_mean", mount, mount, 30, 21);
  Diagnostics diagnostics;
  EstimatorSettings settings;
  settings.window.joint_refinement = false;
  const ExtrinsicsOutcome o = testing::run_extrinsics_case(c, settings, diagnostics);
  ASSERT_TRUE(o.estimate.has_value());
  report("nominal mounting, mean of frames", o);
  EXPECT_LT(o.error_to_truth.translation, 0.02);
  EXPECT_LT(o.error_to_truth.rotation, 1.0 * kDeg);
}

}  // namespace
}  // namespace proxfusion::artag_extrinsics
