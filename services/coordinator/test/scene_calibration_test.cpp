// Table I's experiment on a fake lab: a camera whose AR-tag extrinsics are off by a known rigid
// error, cubes whose vision centroids are exact in the camera frame, fingers that find the true
// centroid, and the real correction arithmetic (calibration_core). The experiment must bring the
// offset down as Algorithm 1 says, and survive behaviours that fail, time out or never answer,
// seeds that fail every try, and a restart in the middle of a seed.
#include "proxfusion/coordinator/scene_calibration.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <google/protobuf/text_format.h>

#include <functional>

#include "proxfusion/calibration/correction.h"

namespace proxfusion::coordinator {
namespace {

class FakeLab : public Lab {
 public:
  FakeLab() {
    const std::vector<Vector3> cubes = {{0.45, -0.20, 0.0125}, {0.60, 0.15, 0.0125}, {0.70, -0.05, 0.0125},
                                        {0.50, 0.20, 0.0125},  {0.65, 0.30, 0.0125}, {0.40, 0.05, 0.0125}};
    for (size_t i = 0; i < cubes.size(); ++i) truth_.objects.push_back({"cube_" + std::to_string(i), "cube", cubes[i]});
    truth_.scene = "fake";
  }

  // What a behaviour call answers, by call number (0-based); the default finds the true centroid.
  std::function<BehaviourReply(int call, const BehaviourCall&)> behaviour = [this](int, const BehaviourCall& c) {
    return touch(c);
  };
  int behaviour_calls = 0;
  int resets = 0;
  std::vector<std::string> phases;
  // Base measurements and touches in the order they came, with where the arm was (a base
  // measurement) or the estimate (a touch).
  std::vector<std::pair<std::string, Vector3>> events;
  Vector3 arm_position = Vector3::Zero();
  bool base_answers_ok = true;
  uint32_t base_samples = 0;

  // An arm whose kinematics are off by a constant: it reports every position `error` away from
  // the truth, so touch finds each cube there (the cube's centre in the arm's frame).
  void set_arm_error(const Vector3& error) {
    for (auto& o : truth_.objects) o.centroid_arm = o.centroid + error;
  }
  // A camera whose published focal length is `published_over_true` times its true one: it sees the
  // scene's camera-frame x and y shrunk by that factor. `correction` is the calibration's.
  double published_over_true = 1.0;
  calibration::CorrectionOptions correction;

  BehaviourReply touch(const BehaviourCall& call) const {
    const GroundTruth::Object* nearest = nullptr;
    for (const auto& o : truth_.objects) {
      if (!nearest || (o.centroid - call.estimate).norm() < (nearest->centroid - call.estimate).norm()) nearest = &o;
    }
    BehaviourReply r;
    r.status = BehaviourReply::Status::kSucceeded;
    r.points["centroid"] =
        nearest->centroid_arm.value_or(nearest->centroid) + Vector3(0.0003, -0.0002, 0.0001);  // the fingers' error
    return r;
  }

  GroundTruth reset_scene(uint32_t seed, const std::string&) override {
    ++resets;
    truth_.seed = seed;
    ++truth_.trial;
    pairs_.clear();
    return truth_;
  }
  GroundTruth ground_truth(StampNs) override { return truth_; }
  StampNs move_arm(const Vector3& position, double) override {
    arm_position = position;
    return stamp_ += 1000;
  }
  std::pair<Isometry3, StampNs> settled_extrinsics(StampNs, uint32_t) override { return {X_raw(), stamp_}; }
  std::vector<VisionFrame> vision(StampNs, StampNs, uint32_t frames, std::optional<TablePlane>* table) override {
    std::vector<VisionFrame> out(frames);
    for (auto& f : out) {
      uint32_t track = 10;
      for (const auto& o : truth_.objects) {
        const Vector3 p_Camera =
            calibration::scale_camera_xy(X_true_.inverse() * o.centroid, 1.0 / published_over_true);
        f.objects.push_back({track++, "cube", X_raw() * p_Camera, p_Camera});
      }
      f.objects.push_back({99, "mug", X_raw() * Vector3(0.1, 0.1, 1.0), Vector3(0.1, 0.1, 1.0)});  // not a cube
    }
    *table = TablePlane(0, 0, 1, 0);
    return out;
  }
  CalibrationState clear_calibration() override {
    pairs_.clear();
    return state();
  }
  CalibrationState add_calibration_pair(const std::string& id, const Vector3& p_Camera,
                                        const Vector3& p_Base) override {
    pairs_.push_back({id, p_Camera, p_Base});
    return state();
  }
  BehaviourReply run_behaviour(const BehaviourCall& call) override {
    events.push_back({"touch", call.estimate});
    return behaviour(behaviour_calls++, call);
  }
  FingerBaseResult measure_finger_base(uint32_t samples, double) override {
    events.push_back({"finger_base", arm_position});
    base_samples = samples;
    return {base_answers_ok, base_answers_ok ? "measured" : "refused: sensor 3 saturated"};
  }
  std::vector<Vector3> camera_points(StampNs) override { return {}; }
  std::pair<Isometry3, CameraToBase> latest_extrinsics() override {
    return {X_raw(), CameraToBase(state().X_BaseCamera_corrected, state().camera_xy_scale)};
  }
  void progress(const Progress& p) override { phases.push_back(p.phase); }

 private:
  Isometry3 X_raw() const { return E_ * X_true_; }
  CalibrationState state() const {
    const auto c = calibration::compute_correction(pairs_, X_raw(), correction);
    CalibrationState s;
    s.update = static_cast<int>(c.type);
    s.pair_count = static_cast<uint32_t>(pairs_.size());
    s.X_BaseCamera_corrected = c.T * X_raw();
    s.camera_xy_scale = c.camera_xy_scale;
    return s;
  }

  GroundTruth truth_;
  StampNs stamp_ = 1000;
  std::vector<calibration::CentroidPair> pairs_;
  // The camera about 1 m from the cubes, and the bent tag bracket's error.
  Isometry3 X_true_ = make_pose_rpy(Vector3(1.25, 0.0, 0.65), -2.2, 0.0, 1.57);
  Isometry3 E_ = make_pose_rpy(Vector3(0.02, -0.015, 0.01), 0.02, -0.01, 0.03);
};

pb::SceneCalibrationExperiment settings(std::vector<uint32_t> seeds) {
  pb::SceneCalibrationExperiment e;
  for (uint32_t s : seeds) e.add_seeds(s);
  return e;
}

DurableStore fresh_store(const std::string& name) {
  const std::string dir = std::string(::testing::TempDir()) + "/coordinator_" + name + "_" + std::to_string(getpid());
  std::system(("rm -rf " + dir).c_str());
  return DurableStore(dir + "/experiment.state.textproto");
}

TEST(SceneCalibration, TheOffsetFallsAsCubesAreVerified) {
  FakeLab lab;
  const pb::SeedRun run = run_scene_calibration_seed(lab, settings({1}), 1, 0, 1);
  ASSERT_EQ(run.rows_size(), 6);
  EXPECT_EQ(run.cubes_seen_by_vision(), 6u) << "the mug is not a cube";
  EXPECT_GT(run.rows(0).mean_offset_cm(), 1.5);
  EXPECT_EQ(run.rows(1).update(), "translation");
  EXPECT_LT(run.rows(1).mean_offset_cm(), run.rows(0).mean_offset_cm());
  for (int k = 3; k <= 5; ++k) {
    EXPECT_EQ(run.rows(k).update(), "rigid transformation");
    EXPECT_LT(run.rows(k).mean_offset_cm(), 0.1) << "row " << k;
  }
  EXPECT_EQ(lab.behaviour_calls, 5);
  EXPECT_LT(run.touch_error_mm_mean(), 0.5);
}

TEST(SceneCalibration, TheCameraScaleUndoesAFocalErrorThatTheRigidRowsCannot) {
  FakeLab rigid, scaled;
  rigid.published_over_true = scaled.published_over_true = 1.02;
  scaled.correction.camera_scale_min_pairs = 4;
  const pb::SeedRun r = run_scene_calibration_seed(rigid, settings({1}), 1, 0, 1);
  const pb::SeedRun s = run_scene_calibration_seed(scaled, settings({1}), 1, 0, 1);
  ASSERT_EQ(r.rows_size(), 6);
  ASSERT_EQ(s.rows_size(), 6);
  EXPECT_EQ(s.rows(3).update(), "rigid transformation");
  EXPECT_NEAR(s.rows(3).mean_offset_cm(), r.rows(3).mean_offset_cm(), 1e-9) << "the same until the fourth pair";
  for (int k = 4; k <= 5; ++k) {
    EXPECT_EQ(s.rows(k).update(), "rigid + camera scale");
    // The rigid rows keep 3.2-3.4 mm of the focal error; the scale takes most of it out (what
    // remains, 0.5-0.6 mm, is the prior's pull of the scale towards 1).
    EXPECT_GT(r.rows(k).mean_offset_cm(), 0.25) << "row " << k;
    EXPECT_LT(s.rows(k).mean_offset_cm(), 0.08) << "row " << k;
  }
  EXPECT_NEAR(s.camera_xy_scale(), 1.02, 0.003);
  EXPECT_EQ(r.camera_xy_scale(), 1.0);
  // Touch estimates went through the scale too: every search started near its cube.
  EXPECT_EQ(scaled.behaviour_calls, 5);
}

TEST(SceneCalibration, AnArmErrorStaysInTheWorldOffsetsAndLeavesTheArmFramesOnesSmall) {
  FakeLab lab;
  const Vector3 arm_error(0.004, -0.003, 0.002);  // 5.4 mm
  lab.set_arm_error(arm_error);
  const pb::SeedRun run = run_scene_calibration_seed(lab, settings({1}), 1, 0, 1);
  ASSERT_EQ(run.rows_size(), 6);
  EXPECT_NEAR(run.arm_error_mm(), 1000.0 * arm_error.norm(), 1e-6);
  for (int k = 3; k <= 5; ++k) {
    // Calibrated to touch, vision agrees with the arm and so inherits the arm's error.
    EXPECT_LT(run.rows(k).mean_offset_arm_cm(), 0.1) << "row " << k;
    EXPECT_NEAR(run.rows(k).mean_offset_cm(), 100.0 * arm_error.norm(), 0.1) << "row " << k;
  }
  EXPECT_LT(run.touch_error_arm_mm_mean(), 0.5);
  EXPECT_NEAR(run.touch_error_mm_mean(), 1000.0 * arm_error.norm(), 0.5);
  ASSERT_GT(run.cubes_size(), 0);
  EXPECT_NEAR(run.cubes(0).arm_x() - run.cubes(0).true_x(), arm_error.x(), 1e-9);
  for (const auto& c : run.cubes()) {
    ASSERT_EQ(c.has_touched_x(), c.touched()) << c.id();
    if (c.touched()) {
      EXPECT_NEAR(c.touched_x() - c.arm_x(), 0.0003, 1e-9) << "the fake fingers' error, " << c.id();
    }
  }

  pb::SceneCalibrationReport report;
  *report.add_runs() = run;
  for (const auto& row : aggregate_rows({run})) *report.add_rows() = row;
  EXPECT_NEAR(report.rows(5).mean_offset_arm_cm(), run.rows(5).mean_offset_arm_cm(), 1e-12);
  EXPECT_NE(format_table(report).find("arm frame"), std::string::npos);
}

TEST(SceneCalibration, WithoutAnArmErrorBothFramesAgreeAndTheTableHasNoArmColumns) {
  FakeLab lab;
  const pb::SeedRun run = run_scene_calibration_seed(lab, settings({1}), 1, 0, 1);
  for (const auto& row : run.rows()) EXPECT_DOUBLE_EQ(row.mean_offset_arm_cm(), row.mean_offset_cm());
  EXPECT_EQ(run.arm_error_mm(), 0.0);
  pb::SceneCalibrationReport report;
  *report.add_runs() = run;
  EXPECT_EQ(format_table(report).find("arm frame"), std::string::npos);
}

TEST(SceneCalibration, ACubeTheFingersDoNotFindIsSkippedAndAnotherVerified) {
  FakeLab lab;
  lab.behaviour = [&lab](int call, const BehaviourCall& c) {
    if (call != 1) return lab.touch(c);
    BehaviourReply r;
    r.status = BehaviourReply::Status::kFailed;
    r.message = "no cube between the fingers";
    return r;
  };
  const pb::SeedRun run = run_scene_calibration_seed(lab, settings({1}), 1, 0, 1);
  EXPECT_EQ(run.searches_failed(), 1u);
  EXPECT_EQ(run.rows_size(), 6) << "five cubes verified of the six";
  EXPECT_EQ(lab.behaviour_calls, 6);
}

// The fingers' search wandered onto a neighbour (an estimate off by more than the search radius):
// the touch is a real cube's centre, but not this one's. Paired, it would pull the correction
// 10-20 cm off; it is rejected and another cube verified.
TEST(SceneCalibration, ATouchThatFoundANeighbourIsNotPaired) {
  FakeLab lab;
  lab.behaviour = [&](int call, const BehaviourCall& c) {
    BehaviourCall elsewhere = c;
    if (call == 1) {
      // The cube farthest from the estimate: whichever the experiment asked for, a neighbour.
      elsewhere.estimate = c.estimate + (c.estimate.y() > 0 ? Vector3(0, -0.3, 0) : Vector3(0, 0.3, 0));
    }
    return lab.touch(elsewhere);
  };
  const pb::SeedRun run = run_scene_calibration_seed(lab, settings({1}), 1, 0, 1);
  EXPECT_EQ(run.touches_rejected(), 1u);
  EXPECT_EQ(run.searches_failed(), 1u);
  EXPECT_EQ(run.rows_size(), 6) << "five cubes verified of the six";
  EXPECT_EQ(lab.behaviour_calls, 6);
  for (int k = 3; k <= 5; ++k) EXPECT_LT(run.rows(k).mean_offset_cm(), 0.1) << "row " << k;
}

TEST(SceneCalibration, BeforeEachTouchTheFingersBaseValuesAreMeasuredHighOverTheCube) {
  FakeLab lab;
  pb::SceneCalibrationExperiment e = settings({1});
  const pb::SeedRun run = run_scene_calibration_seed(lab, e, 1, 0, 1);
  ASSERT_EQ(lab.events.size(), 10u) << "a base measurement, then the touch, for each of 5 cubes";
  for (size_t i = 0; i < lab.events.size(); i += 2) {
    EXPECT_EQ(lab.events[i].first, "finger_base") << i;
    EXPECT_EQ(lab.events[i + 1].first, "touch") << i;
    // Over the estimate the search starts from, the tool 25 cm above it (the fingertips 15 cm).
    const Vector3 from_estimate = lab.events[i].second - lab.events[i + 1].second;
    EXPECT_NEAR(from_estimate.head<2>().norm(), 0.0, 1e-12) << i;
    EXPECT_NEAR(from_estimate.z(), e.finger_base_tool_height(), 1e-12) << i;
  }
  EXPECT_EQ(lab.base_samples, 10u) << "the paper's ten readings";
  EXPECT_EQ(run.finger_base_failures(), 0u);
}

TEST(SceneCalibration, ARefusedBaseMeasurementIsCountedAndTheSearchRunsOnTheValuesInUse) {
  FakeLab lab;
  lab.base_answers_ok = false;
  const pb::SeedRun run = run_scene_calibration_seed(lab, settings({1}), 1, 0, 1);
  EXPECT_EQ(run.finger_base_failures(), 5u);
  EXPECT_EQ(run.rows_size(), 6) << "every cube still verified";
  EXPECT_EQ(lab.behaviour_calls, 5);
  pb::SceneCalibrationReport report;
  *report.add_runs() = run;
  EXPECT_NE(format_table(report).find("finger base values not measured before 5 touches"), std::string::npos)
      << format_table(report);
}

TEST(SceneCalibration, NoBaseMeasurementWhenItsSamplesAreZero) {
  FakeLab lab;
  pb::SceneCalibrationExperiment e = settings({1});
  e.set_finger_base_samples(0);
  run_scene_calibration_seed(lab, e, 1, 0, 1);
  for (const auto& event : lab.events) EXPECT_EQ(event.first, "touch");
  EXPECT_EQ(lab.events.size(), 5u);
}

TEST(SceneCalibration, ABehaviourThatTimesOutOrNeverAnswersFailsTheTryAndTheSeedIsRunAgain) {
  for (auto status : {BehaviourReply::Status::kTimedOut, BehaviourReply::Status::kNoAnswer}) {
    FakeLab lab;
    lab.behaviour = [&lab, status](int call, const BehaviourCall& c) {
      if (call != 2) return lab.touch(c);
      BehaviourReply r;
      r.status = status;
      r.message = "exploration did not finish";
      return r;
    };
    const auto report = run_scene_calibration(lab, settings({1, 2}), fresh_store("retry"));
    ASSERT_EQ(report.runs_size(), 2);
    EXPECT_EQ(report.runs(0).attempts(), 2u);
    EXPECT_EQ(report.runs(1).attempts(), 1u);
    EXPECT_EQ(report.seeds_completed(), 2u);
    EXPECT_EQ(report.failed_seeds_size(), 0);
    EXPECT_EQ(lab.resets, 3) << "the failed try's seed starts again from a reset scene";
    ASSERT_EQ(report.rows_size(), 6);
    EXPECT_EQ(report.rows(5).seeds(), 2u);
  }
}

TEST(SceneCalibration, ASeedThatFailsEveryTryIsReportedAsFailedNotDropped) {
  FakeLab lab;
  lab.behaviour = [&lab](int, const BehaviourCall& c) {
    if (lab.resets == 1 || lab.resets == 2) {  // seed 1, both tries
      BehaviourReply r;
      r.status = BehaviourReply::Status::kTimedOut;
      r.message = "goal timed out";
      return r;
    }
    return lab.touch(c);
  };
  auto e = settings({1, 2});
  e.set_seed_attempts(2);
  const auto report = run_scene_calibration(lab, e, fresh_store("failed"));
  ASSERT_EQ(report.runs_size(), 2);
  EXPECT_TRUE(report.runs(0).has_failure());
  EXPECT_NE(report.runs(0).failure().find("goal timed out"), std::string::npos) << report.runs(0).failure();
  EXPECT_EQ(report.seeds_size(), 2);
  EXPECT_EQ(report.seeds_completed(), 1u);
  ASSERT_EQ(report.failed_seeds_size(), 1);
  EXPECT_EQ(report.failed_seeds(0), 1u);
  ASSERT_EQ(report.rows_size(), 6);
  EXPECT_EQ(report.rows(0).seeds(), 1u) << "rows come from completed seeds only";
  const std::string table = format_table(report);
  EXPECT_NE(table.find("2 seeds, 1 completed; FAILED: 1"), std::string::npos) << table;
}

TEST(SceneCalibration, ARestartResumesWithTheSeedItWasOnAndCountsTheTry) {
  const DurableStore store = fresh_store("resume");
  auto e = settings({1, 2, 3});
  {
    // The first life finished seed 1 and died during seed 2.
    FakeLab first;
    pb::ExperimentState state;
    std::string fingerprint;
    google::protobuf::TextFormat::PrintToString(e, &fingerprint);
    state.set_experiment("scene_calibration");
    state.set_config_fingerprint(fingerprint);
    *state.add_finished() = run_scene_calibration_seed(first, e, 1, 0, 3);
    state.mutable_finished(0)->set_attempts(1);
    state.set_current_seed(2);
    state.set_current_attempts(1);
    store.save(state);
  }
  FakeLab second;
  const auto report = run_scene_calibration(second, e, store);
  ASSERT_EQ(report.runs_size(), 3);
  EXPECT_EQ(report.runs(0).seed(), 1u);
  EXPECT_EQ(report.runs(1).seed(), 2u);
  EXPECT_EQ(report.runs(1).attempts(), 2u) << "the try the first life died in counts";
  EXPECT_TRUE(report.runs(0).carried_over());
  EXPECT_FALSE(report.runs(1).carried_over());
  EXPECT_EQ(second.resets, 2) << "seeds 2 and 3 only";
  EXPECT_EQ(report.seeds_completed(), 3u);
  pb::ExperimentState left;
  ASSERT_EQ(store.load(&left, nullptr), DurableStore::LoadStatus::kLoaded) << "kept until the caller's job ends";
  EXPECT_EQ(left.finished_size(), 3);
  // Run again (a restart after the experiment ended, before the job did): nothing runs again.
  FakeLab third;
  const auto again = run_scene_calibration(third, e, store);
  EXPECT_EQ(third.resets, 0);
  ASSERT_EQ(again.runs_size(), 3);
  for (const auto& run : again.runs()) EXPECT_TRUE(run.carried_over());
}

TEST(SceneCalibration, ASeedWhoseLastTryDiedWithTheCoordinatorKeepsTheEarlierTriesReason) {
  const DurableStore store = fresh_store("reason");
  auto e = settings({5});
  e.set_seed_attempts(2);
  std::string fingerprint;
  google::protobuf::TextFormat::PrintToString(e, &fingerprint);
  pb::ExperimentState state;
  state.set_experiment("scene_calibration");
  state.set_config_fingerprint(fingerprint);
  state.set_current_seed(5);
  state.set_current_attempts(2);  // try 1 failed, the coordinator died in try 2
  state.set_current_failure("timed out after 20 s waiting for the arm");
  store.save(state);
  FakeLab lab;
  const auto report = run_scene_calibration(lab, e, store);
  ASSERT_EQ(report.failed_seeds_size(), 1);
  EXPECT_EQ(report.runs(0).failure(), "timed out after 20 s waiting for the arm");
  EXPECT_EQ(lab.resets, 0) << "no try left";
}

TEST(SceneCalibration, AStopDuringASeedKeepsTheProgressForTheNextStart) {
  const DurableStore store = fresh_store("stop");
  FakeLab lab;
  lab.behaviour = [](int, const BehaviourCall&) -> BehaviourReply { throw LabStopped(); };
  EXPECT_THROW(run_scene_calibration(lab, settings({4}), store), LabStopped);
  pb::ExperimentState state;
  ASSERT_EQ(store.load(&state, nullptr), DurableStore::LoadStatus::kLoaded);
  EXPECT_EQ(state.current_seed(), 4u);
  EXPECT_EQ(state.current_attempts(), 1u);
}

TEST(SelectCubes, KeepsCubeLabelsOnTheTableSeenOften) {
  pb::SceneCalibrationExperiment e;
  e.add_cube_labels("wooden_cube");
  std::vector<VisionFrame> frames(3);
  for (auto& f : frames) {
    f.objects.push_back({1, "wooden_cube", Vector3(0.5, 0, 0.0125), Vector3(0, 0, 1)});
    f.objects.push_back({2, "wooden_cube", Vector3(0.5, 0, 0.30), Vector3(0, 0, 2)});  // held high: not on the table
    f.objects.push_back({3, "mug", Vector3(0.6, 0, 0.05), Vector3(0, 0, 3)});
  }
  frames[0].objects.push_back({4, "wooden_cube", Vector3(0.7, 0, 0.0125), Vector3(0, 0, 4)});  // one frame of three
  frames[2].objects[0].p_Camera = Vector3(0, 0, 1.3);
  const auto cubes = select_cubes(frames, TablePlane(0, 0, 1, 0), e);
  ASSERT_EQ(cubes.size(), 2u);
  EXPECT_EQ(cubes[0].track_id, 1u);
  EXPECT_NEAR(cubes[0].p_camera.z(), 1.1, 1e-12) << "averaged over the frames";
  EXPECT_EQ(cubes[1].track_id, 4u) << "a third of the frames is enough";
}

TEST(SelectCubes, TheModelCentreIsHalfACubeUpTheRecognisedModelsAxisFromItsOrigin) {
  pb::SceneCalibrationExperiment e;
  e.add_cube_labels("wooden_cube");
  e.set_cube_size(0.025);
  std::vector<VisionFrame> frames(2);
  for (auto& f : frames) {
    // The visible sides pull the centroid 4 mm towards the camera (+x) and 3 mm up.
    f.objects.push_back({1, "wooden_cube", Vector3(0.504, 0, 0.0155), Vector3(0, 0, 1)});
    f.objects.back().model_origin = Vector3(0.5, 0, 0);
    // Recognised lying on a side: the box's origin is a face centre, its +z points inwards.
    f.objects.back().model_up = Vector3(0, 1, 0);
  }
  frames[1].objects[0].model_origin = Vector3(0.5, -0.0125, 0.0125);
  const auto cubes = select_cubes(frames, TablePlane(0, 0, 1, 0), e);
  ASSERT_EQ(cubes.size(), 1u);
  // Frame 0: origin + 12.5 mm along y; frame 1: the box centre (0.5, 0, 0.0125) itself.
  const Vector3 expected = 0.5 * (Vector3(0.5, 0.0125, 0) + Vector3(0.5, 0, 0.0125)) - Vector3(0.504, 0, 0.0155);
  EXPECT_LT((cubes[0].model_offset_base - expected).norm(), 1e-12);
}

}  // namespace
}  // namespace proxfusion::coordinator
