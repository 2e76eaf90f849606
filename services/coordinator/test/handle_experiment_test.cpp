// Table II's experiment on a fake lab: a mug whose handle the camera sees only when it faces the
// camera, fingers that find it wherever it is, a grasp that turns the cup, and the scoring,
// retries, resume and the merged cloud's figures.
#include "proxfusion/coordinator/handle_experiment.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <fstream>
#include <functional>
#include <random>

#include "proxfusion/common/filesystem.h"
#include "proxfusion/coordinator/handle_report.h"
#include "proxfusion/mesh/triangle_mesh.h"

namespace proxfusion::coordinator {
namespace {

constexpr double kDeg = M_PI / 180.0;
const Vector3 kHandleInCup(0.0565, -0.0026, 0.042);  // the YCB mug's handle centre, its frame

Isometry3 cup_pose(const Vector3& at, double yaw) {
  Isometry3 X = Isometry3::Identity();
  X.translation() = at;
  X.linear() = Eigen::AngleAxisd(yaw, Vector3::UnitZ()).toRotationMatrix();
  return X;
}

class MugLab : public Lab {
 public:
  MugLab() { place(0.7); }

  // The camera sees the handle when it points within this much of the camera's direction (+x).
  double visible_within = 80 * kDeg;
  std::function<BehaviourReply(const BehaviourCall&)> find_handle = [this](const BehaviourCall& c) {
    return fingers(c);
  };
  int resets = 0, find_calls = 0, grasp_calls = 0, scan_calls = 0;
  std::vector<std::string> scenes;
  std::vector<double> turns;

  double yaw() const { return yaw_; }
  void push(const Vector3& by) { at_ += by; }
  double bearing() const { return std::atan2(std::sin(yaw_ + bearing_offset()), std::cos(yaw_ + bearing_offset())); }

  GroundTruth reset_scene(uint32_t seed, const std::string& scene) override {
    ++resets;
    scenes.push_back(scene);
    scene_ = scene;
    place(0.3 + 0.1 * seed);
    truth_.seed = seed;
    ++truth_.trial;
    return ground_truth(0);
  }
  GroundTruth ground_truth(StampNs) override {
    GroundTruth t = truth_;
    t.scene = scene_;
    t.objects.clear();
    if (scene_ == "cubes") {
      for (const auto& c : cubes_) t.objects.push_back({"cube_" + std::to_string(t.objects.size()), "cube", c});
      return t;
    }
    GroundTruth::Object mug{"mug", "mesh:mug_visual", X() * Vector3(0, 0, 0.04), false};
    mug.X_BaseObject = X();
    mug.has_handle = true;
    mug.handle_center = X() * kHandleInCup;
    mug.handle_pixels_visible = std::abs(bearing()) < visible_within ? 200 : 0;
    t.objects.push_back(mug);
    return t;
  }
  StampNs move_arm(const Vector3&, double) override { return stamp_ += 1000; }
  std::pair<Isometry3, StampNs> settled_extrinsics(StampNs, uint32_t) override { return {X_raw(), stamp_}; }
  std::vector<VisionFrame> vision(StampNs, StampNs, uint32_t frames, std::optional<TablePlane>* table) override {
    std::vector<VisionFrame> out(frames);
    const GroundTruth t = ground_truth(0);
    for (auto& f : out) {
      uint32_t track = 10;
      for (const auto& o : t.objects) {
        VisionFrame::Object v{track++, o.type == "cube" ? "cube" : "025_mug", o.centroid,
                              X_true_.inverse() * o.centroid};
        if (o.has_handle) v.model_origin = o.X_BaseObject.translation();
        if (o.has_handle && o.handle_pixels_visible > 0) {
          v.handle_visible = true;
          v.handle_position = o.handle_center + Vector3(0.003, 0, 0);
          v.handle_angle = bearing() + 2 * kDeg;
        }
        f.objects.push_back(v);
      }
    }
    *table = TablePlane(0, 0, 1, 0);
    return out;
  }
  CalibrationState clear_calibration() override { return {}; }
  CalibrationState add_calibration_pair(const std::string&, const Vector3&, const Vector3&) override {
    CalibrationState s;
    s.update = 1;
    s.pair_count = 1;
    s.X_BaseCamera_corrected = X_true_;
    return s;
  }
  BehaviourReply run_behaviour(const BehaviourCall& call) override {
    if (call.behaviour == "find_handle") {
      ++find_calls;
      return find_handle(call);
    }
    if (call.behaviour == "grasp_and_turn") return grasp(call);
    if (call.behaviour == "scan_object") return scan(call);
    BehaviourReply r;  // find_object_centroid on a cube: the true centroid
    r.status = BehaviourReply::Status::kSucceeded;
    Vector3 best = cubes_[0];
    for (const auto& c : cubes_) {
      if ((c - call.estimate).norm() < (best - call.estimate).norm()) best = c;
    }
    r.points["centroid"] = best;
    return r;
  }
  FingerBaseResult measure_finger_base(uint32_t, double) override { return {true, "measured"}; }
  std::vector<Vector3> camera_points(StampNs) override {
    // The mug's surface as the camera sees it (its side facing +x), in the optical frame.
    std::vector<Vector3> points;
    const auto mug = mesh::load_obj(shared_data_dir() + "/ycb/025_mug/mug_visual.obj");
    std::mt19937_64 rng(1);
    for (const auto& s : mesh::sample_surface(mug, 3000, rng)) {
      const Vector3 p = X() * s.position.cast<double>();
      if (p.x() > X().translation().x()) points.push_back(X_true_.inverse() * p);
    }
    points.push_back(X_true_.inverse() * Vector3(0.2, 0.3, 0.0));  // the table far away: cropped
    return points;
  }
  std::pair<Isometry3, CameraToBase> latest_extrinsics() override { return {X_raw(), X_true_}; }
  void progress(const Progress&) override {}

  BehaviourReply fingers(const BehaviourCall& call) const {
    BehaviourReply r;
    if ((call.estimate - X().translation()).head<2>().norm() > 0.03) {
      r.status = BehaviourReply::Status::kFailed;
      r.message = "no cup between the fingers";
      return r;
    }
    r.status = BehaviourReply::Status::kSucceeded;
    r.points["handle"] = X() * kHandleInCup + Vector3(0.004, 0, 0);
    r.points["axis"] = X().translation();
    r.values["bearing"] = bearing() + 1 * kDeg;
    return r;
  }

 private:
  static double bearing_offset() { return std::atan2(kHandleInCup.y(), kHandleInCup.x()); }
  Isometry3 X() const { return cup_pose(at_, yaw_); }
  Isometry3 X_raw() const { return E_ * X_true_; }
  void place(double yaw) { yaw_ = yaw; }

  BehaviourReply grasp(const BehaviourCall& call) {
    ++grasp_calls;
    BehaviourReply r;
    if ((call.estimate - X() * kHandleInCup).norm() > 0.015) {
      r.status = BehaviourReply::Status::kFailed;
      r.values["grasped"] = 0;
      return r;
    }
    const double turn = call.parameters.at("turn");
    turns.push_back(turn);
    yaw_ += turn;
    r.status = BehaviourReply::Status::kSucceeded;
    r.values["grasped"] = 1;
    r.values["turned"] = turn;
    return r;
  }
  BehaviourReply scan(const BehaviourCall&) {
    ++scan_calls;
    BehaviourReply r;
    r.status = BehaviourReply::Status::kSucceeded;
    // Points 1 mm off the outside of the mug, all round at the sensors' heights, as the fingers
    // measure them; the handle's among them.
    const auto mug = mesh::load_obj(shared_data_dir() + "/ycb/025_mug/mug_visual.obj");
    std::mt19937_64 rng(2);
    for (const auto& p : mesh::sample_surface(mug, 4000, rng)) {
      const Vector3 q = p.position.cast<double>(), n = p.normal.cast<double>();
      const Vector3 radial = Vector3(q.x(), q.y(), 0).normalized();
      if (q.z() < 0.02 || q.z() > 0.06 || n.dot(radial) < 0.8) continue;
      if (r.scan.size() >= 60) break;
      r.scan.push_back({X() * (q + 0.001 * n), static_cast<int>(r.scan.size() % 2), 5});
    }
    return r;
  }

  std::string scene_ = "mug";
  Vector3 at_ = Vector3(0.58, 0.01, 0.0);
  double yaw_ = 0.0;
  GroundTruth truth_;
  StampNs stamp_ = 1000;
  std::vector<Vector3> cubes_ = {{0.45, -0.20, 0.0125}, {0.60, 0.15, 0.0125}, {0.70, -0.05, 0.0125}};
  Isometry3 X_true_ = make_pose_rpy(Vector3(1.25, 0.0, 0.65), -2.2, 0.0, 1.57);
  Isometry3 E_ = make_pose_rpy(Vector3(0.02, -0.015, 0.01), 0.02, -0.01, 0.03);
};

pb::HandleSearchExperiment settings(uint32_t trials) {
  pb::HandleSearchExperiment e;
  e.add_seeds(1);
  e.set_trials_per_seed(trials);
  e.set_calibrate_first(false);
  e.set_merged_cloud(false);
  return e;
}

DurableStore fresh_store(const std::string& name) {
  const std::string dir = std::string(::testing::TempDir()) + "/handle_" + name + "_" + std::to_string(getpid());
  make_dirs(dir);
  const DurableStore store(dir + "/state.textproto");
  store.remove();
  return store;
}

TEST(HandleScoring, AHandleIsFoundOnlyWithinTheBearingAndDistanceTolerances) {
  TrueHandle truth;
  truth.axis = Vector3(0.58, 0, 0);
  truth.center = Vector3(0.58 + 0.0565, 0, 0.042);
  truth.bearing = 0.0;
  const auto e = settings(1);
  EXPECT_TRUE(score_handle(true, truth.center + Vector3(0, 0.01, 0), 15 * kDeg, truth, e).found());
  EXPECT_FALSE(score_handle(true, truth.center, 25 * kDeg, truth, e).found()) << "bearing 25 deg off";
  EXPECT_FALSE(score_handle(true, truth.center + Vector3(0, 0.025, 0), 0, truth, e).found()) << "2.5 cm off";
  const auto low = score_handle(true, truth.center + Vector3(0.012, 0, -0.016), 0, truth, e);
  EXPECT_TRUE(low.found()) << "at the sensors' height, 1.2 cm out: 2 cm away in 3D, 1.2 cm in the plane";
  EXPECT_NEAR(low.point_error_cm(), 2.0, 1e-9);
  EXPECT_NEAR(low.point_error_xy_cm(), 1.2, 1e-9);
  EXPECT_FALSE(score_handle(false, truth.center, 0, truth, e).found()) << "not claimed";
  truth.bearing = 179 * kDeg;  // wraps: -178 is 3 degrees from 179
  const auto wrapped = score_handle(true, truth.center, -178 * kDeg, truth, e);
  EXPECT_NEAR(wrapped.bearing_error_deg(), 3.0, 1e-9);
}

TEST(HandleScoring, TurnsAreDrawnFromTheSeedAndTrialWithinTheirRange) {
  const auto e = settings(1);
  EXPECT_EQ(turn_for(3, 7, e), turn_for(3, 7, e));
  EXPECT_NE(turn_for(3, 7, e), turn_for(3, 8, e));
  int negative = 0;
  for (uint32_t t = 0; t < 200; ++t) {
    const double d = std::abs(turn_for(1, t, e)) / kDeg;
    EXPECT_GE(d, 20.0);
    EXPECT_LE(d, 180.0);
    negative += turn_for(1, t, e) < 0 ? 1 : 0;
  }
  EXPECT_GT(negative, 60);
  EXPECT_LT(negative, 140);
}

TEST(HandleScoring, VisionTakesTheCupTrackAndAveragesTheFramesThatSawItsHandle) {
  std::vector<VisionFrame> frames(3);
  for (size_t i = 0; i < frames.size(); ++i) {
    frames[i].objects.push_back({4, "cube", Vector3(0.5, 0.2, 0.01), Vector3::Zero()});
    VisionFrame::Object mug{7, "025_mug", Vector3(0.58, 0.0, 0.04 + 0.001 * i), Vector3::Zero()};
    if (i > 0) {
      mug.handle_visible = true;
      mug.handle_position = Vector3(0.64, 0.01 * i, 0.04);
      mug.handle_angle = (i == 1 ? 179 : -179) * kDeg;  // the mean of these is 180, not 0
    }
    frames[i].objects.push_back(mug);
  }
  const VisionHandle v = vision_handle(frames, settings(1));
  ASSERT_TRUE(v.cup_seen);
  EXPECT_EQ(v.frames_with_cup, 3u);
  EXPECT_EQ(v.frames_with_handle, 2u);
  EXPECT_NEAR(v.centroid.z(), 0.041, 1e-12);
  EXPECT_NEAR(v.point.y(), 0.015, 1e-12);
  EXPECT_NEAR(std::abs(v.bearing), M_PI, 1e-9);
  EXPECT_FALSE(vision_handle({}, settings(1)).cup_seen);
}

TEST(HandleSearch, EveryTrialScoresVisionAndTheFingersAndTurnsTheCupForTheNext) {
  MugLab lab;
  const auto e = settings(12);
  const DurableStore store = fresh_store("trials");
  pb::SceneCalibrationExperiment poses;
  const auto report = run_handle_search(lab, e, poses, store, ::testing::TempDir());
  ASSERT_EQ(report.trials(), 12u);
  ASSERT_EQ(report.records_size(), 12);
  EXPECT_EQ(lab.find_calls, 12) << "find_handle on every trial, even where vision found the handle";
  EXPECT_EQ(lab.grasp_calls, 12);
  uint32_t in_view = 0;
  for (int i = 0; i < report.records_size(); ++i) {
    const auto& t = report.records(i);
    EXPECT_EQ(t.vision().found(), t.handle_in_view()) << "trial " << i;
    EXPECT_TRUE(t.proximity().found()) << "trial " << i;
    EXPECT_NEAR(t.proximity().bearing_error_deg(), 1.0, 1e-6);
    EXPECT_TRUE(t.grasp_succeeded());
    EXPECT_NEAR(t.turn_measured_deg(), t.turn_requested_deg(), 1e-6);
    EXPECT_NEAR(t.turn_requested_deg() * kDeg, turn_for(1, static_cast<uint32_t>(i), e), 1e-9);
    in_view += t.handle_in_view() ? 1 : 0;
  }
  EXPECT_GT(in_view, 0u);
  EXPECT_LT(in_view, 12u) << "the turns must show the camera both sides of the cup";
  ASSERT_EQ(report.rows_size(), 3);
  ASSERT_EQ(report.more_rows_size(), 2);
  EXPECT_EQ(report.rows(0).sensor_data(), "RGB-D");
  EXPECT_EQ(report.rows(0).found(), in_view);
  EXPECT_NEAR(report.rows(0).paper_percent(), 78.13, 1e-9);
  EXPECT_EQ(report.rows(1).found(), 12u);
  EXPECT_EQ(report.rows(2).found(), 12u);
  EXPECT_EQ(report.more_rows(0).found(), in_view) << "vision verified by the fingers: they agree within 20 deg";
  EXPECT_EQ(report.more_rows(1).trials(), in_view);
  EXPECT_DOUBLE_EQ(report.grasp_success_percent(), 100.0);
  const std::string table = format_handle_table(report);
  EXPECT_NE(table.find("Proximity"), std::string::npos) << table;
  const std::string png = std::string(::testing::TempDir()) + "/bearings.png";
  draw_bearings(report, png);
  EXPECT_TRUE(std::ifstream(png).good());
}

TEST(HandleSearch, AScanThatPushesTheCupMarksThatTrialOnly) {
  MugLab lab;
  lab.find_handle = [&lab](const BehaviourCall& c) {
    if (lab.find_calls == 1) lab.push(Vector3(0.005, 0, 0));  // the first scan shoves the cup 5 mm
    return lab.fingers(c);
  };
  const DurableStore store = fresh_store("pushed");
  const auto report =
      run_handle_search(lab, settings(3), pb::SceneCalibrationExperiment(), store, ::testing::TempDir());
  ASSERT_EQ(report.records_size(), 3);
  EXPECT_TRUE(report.records(0).disturbed());
  EXPECT_FALSE(report.records(1).disturbed()) << "the next scan moved nothing";
  EXPECT_FALSE(report.records(2).disturbed());
  EXPECT_EQ(report.objects_disturbed(), 1u);
}

TEST(HandleSearch, ATrialTheFingersNeverAnswerIsTriedAgainThenCountedAsFailed) {
  MugLab lab;
  lab.find_handle = [](const BehaviourCall&) { return BehaviourReply{}; };  // kNoAnswer
  pb::SceneCalibrationExperiment poses;
  poses.set_seed_attempts(2);
  const DurableStore store = fresh_store("failed");
  const auto report = run_handle_search(lab, settings(3), poses, store, ::testing::TempDir());
  EXPECT_EQ(lab.find_calls, 6) << "two tries of each trial";
  EXPECT_EQ(report.trials(), 3u) << "failed trials stay in the count";
  EXPECT_EQ(report.failed_trials(), 3u);
  EXPECT_EQ(report.rows(1).found(), 0u);
  EXPECT_NE(format_handle_table(report).find("3 FAILED"), std::string::npos);
}

TEST(HandleSearch, AMissedHandleIsNotGraspedAndTheCupStaysWhereItWas) {
  MugLab lab;
  lab.find_handle = [](const BehaviourCall&) {
    BehaviourReply r;
    r.status = BehaviourReply::Status::kFailed;
    r.message = "turned 180 degrees without a handle";
    return r;
  };
  const double yaw = lab.yaw();
  const DurableStore store = fresh_store("missed");
  const auto report =
      run_handle_search(lab, settings(2), pb::SceneCalibrationExperiment(), store, ::testing::TempDir());
  EXPECT_EQ(lab.grasp_calls, 0);
  EXPECT_FALSE(report.records(0).proximity().claimed());
  EXPECT_EQ(report.records(0).proximity().message(), "turned 180 degrees without a handle");
  EXPECT_EQ(report.failed_trials(), 0u) << "a miss is a result, not a failure";
  EXPECT_NEAR(lab.yaw(), 0.4, 1e-12) << "seed 1's orientation: nothing turned the cup";
  EXPECT_NE(lab.yaw(), yaw) << "the scene was reset to the seed";
}

TEST(HandleSearch, ARestartResetsTheSeedsSceneAndGoesOnWithTheNextTrial) {
  const auto e = settings(5);
  const pb::SceneCalibrationExperiment poses;
  const DurableStore store = fresh_store("resume");
  {
    MugLab first;
    first.find_handle = [&first](const BehaviourCall& c) {
      if (first.find_calls == 3) throw LabStopped();  // the coordinator stops during trial 2
      return first.fingers(c);
    };
    EXPECT_THROW(run_handle_search(first, e, poses, store, ::testing::TempDir()), LabStopped);
    EXPECT_EQ(first.find_calls, 3);
  }
  MugLab second;
  const auto report = run_handle_search(second, e, poses, store, ::testing::TempDir());
  EXPECT_EQ(second.find_calls, 3) << "trials 2, 3 and 4";
  EXPECT_EQ(second.resets, 1);
  ASSERT_EQ(report.records_size(), 5);
  for (uint32_t i = 0; i < 5; ++i) EXPECT_EQ(report.records(static_cast<int>(i)).trial(), i);
}

TEST(HandleSearch, CalibratesOnTheCubesBeforeTheMugWhenAsked) {
  MugLab lab;
  auto e = settings(1);
  e.set_calibrate_first(true);
  pb::SceneCalibrationExperiment poses;
  poses.set_cubes_to_verify(2);
  poses.set_vision_frames(1);
  const DurableStore store = fresh_store("calibrate");
  const auto report = run_handle_search(lab, e, poses, store, ::testing::TempDir());
  ASSERT_EQ(lab.scenes.size(), 2u);
  EXPECT_EQ(lab.scenes[0], "cubes");
  EXPECT_EQ(lab.scenes[1], "mug");
  ASSERT_EQ(report.calibrations_size(), 1);
  EXPECT_TRUE(report.calibrations(0).failure().empty()) << report.calibrations(0).failure();
  EXPECT_GT(report.calibrations(0).offset_before_cm(), 1.0);
  EXPECT_LT(report.calibrations(0).offset_after_cm(), 0.01);
  EXPECT_EQ(report.trials(), 1u);
}

TEST(MergedCloud, FingerPointsOnTheSurfaceAndCameraPointsCloserAfterTheCalibration) {
  MugLab lab;
  auto e = settings(1);
  e.set_merged_cloud(true);
  const std::string dir = std::string(::testing::TempDir()) + "/merged_" + std::to_string(getpid());
  const DurableStore store = fresh_store("merged");
  const auto report = run_handle_search(lab, e, pb::SceneCalibrationExperiment(), store, dir);
  ASSERT_TRUE(report.has_merged_cloud());
  const auto& m = report.merged_cloud();
  ASSERT_TRUE(m.failure().empty()) << m.failure();
  EXPECT_EQ(lab.scan_calls, 1);
  EXPECT_EQ(m.finger_points(), 60u);
  EXPECT_LT(m.finger_distance_mean_mm(), 3.0);
  EXPECT_GE(m.finger_points_on_handle(), 1u);
  EXPECT_GT(m.camera_points(), 500u) << "the table point is cropped, the cup's kept";
  EXPECT_LT(m.camera_distance_mean_after_mm(), 0.5) << "corrected = true in the fake";
  EXPECT_GT(m.camera_distance_mean_before_mm(), 5.0);
  std::ifstream pcd(m.pcd());
  std::string line;
  std::getline(pcd, line);
  std::getline(pcd, line);
  std::getline(pcd, line);
  EXPECT_EQ(line, "FIELDS x y z rgb source");
  EXPECT_TRUE(std::ifstream(m.png()).good());
}

}  // namespace
}  // namespace proxfusion::coordinator
