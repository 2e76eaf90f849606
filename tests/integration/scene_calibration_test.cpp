// Table I across every service over loopback DDS: robot_sim, camera_capture, artag_extrinsics,
// perception, finger_sensing, calibration, exploration and the coordinator, each its real
// executable. One seed, three cubes verified: the corrected extrinsics must bring the vision
// centroids much closer to the truth than the AR tag alone, without moving a cube. Two more runs
// kill the calibration service, and the exploration service in the middle of a goal, and restart
// them.
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <csignal>
#include <fstream>
#include <mutex>
#include <sstream>

#include "proxfusion/testing/test_system.h"
#include "proxfusion/transport/qos.h"
#include "report.pb.h"

namespace proxfusion {
namespace {

using namespace std::chrono_literals;
namespace ids = proxfusion_msgs::msg;

struct Experiment {
  testing::TestSystem system;
  // Filled on the DDS listener thread, read on the test's: every access holds `mutex`.
  mutable std::mutex mutex;
  std::vector<ids::ExperimentProgress> progress;
  std::vector<ids::ExplorationFeedback> exploration_feedback;
  Subscription progress_sub, feedback_sub;

  std::string coordinator_config;

  /// `coordinator_replicas`: 0 starts one coordinator, "coordinator", without replication; N > 0
  /// starts N ACTIVE_STANDBY replicas, "coordinator_0" and on (the election picks the active one).
  /// `cubes_to_verify`: the touches a seed makes (the shipped calibration fits the camera scale
  /// from the fourth on).
  explicit Experiment(const std::string& name, const std::string& seeds = "seeds: 7", int coordinator_replicas = 0,
                      int cubes_to_verify = 3)
      : system(name) {
    const std::string dir = system.log_dir();
    system.start_service("robot_sim", "robot_sim", "robot_sim.textproto");
    system.start_service("camera_capture", "camera_capture", "camera_capture.textproto");
    system.start_service("artag_extrinsics", "artag_extrinsics", "artag_extrinsics.textproto");
    system.start_service("perception", "perception", "perception.textproto");
    system.start_service("finger_sensing", "finger_sensing", "finger_sensing.textproto");
    start_calibration();
    system.start_service("exploration", "exploration", "exploration.textproto");
    progress_sub = system.node().subscribe<ids::ExperimentProgress>(
        "rt/experiment/progress", qos::kLatched,
        [this](const ids::ExperimentProgress& p) {
          std::lock_guard<std::mutex> lock(mutex);
          progress.push_back(p);
        },
        SubscribeOptions{1024});
    feedback_sub = system.node().subscribe<ids::ExplorationFeedback>(
        "rt/exploration/feedback", qos::kCommand,
        [this](const ids::ExplorationFeedback& f) {
          std::lock_guard<std::mutex> lock(mutex);
          exploration_feedback.push_back(f);
        },
        SubscribeOptions{1024});
    // A config of its own (repeated fields such as seeds append in an --override).
    coordinator_config = system.write_file("coordinator.textproto", R"(
service { instance: "test" }
scene_calibration {
  )" + seeds + R"(
  cubes_to_verify: )" + std::to_string(cubes_to_verify) + R"(
  cube_size: 0.025
  tag_pose_position { x: 0.55 y: 0.0 z: 0.25 }
  home_position { x: 0.30 y: 0.42 z: 0.32 }
  goal_timeout_s: 60
  cube_labels: "wooden_cube"
}
exit_when_done: true
report_dir: ")" + dir + R"(/reports"
state_dir: ")" + dir + R"(/state"
)");
    if (coordinator_replicas == 0) start_coordinator();
    for (int i = 0; i < coordinator_replicas; ++i) start_coordinator_replica("coordinator_" + std::to_string(i));
  }

  void start_coordinator() { system.start("coordinator", "coordinator", {"--config", coordinator_config}); }
  /// A coordinator replica in ACTIVE_STANDBY mode: of those started, the first claims the job.
  launch::Process& start_coordinator_replica(const std::string& name) {
    // Claims after 8 s, not 4: discovery took up to 4.4 s here under load (restart_rediscovery_test),
    // and replicas started together that claim before they hear each other split the brain.
    const std::string replication = system.write_file(
        "coordinator_replication.textproto", "service { replication { mode: ACTIVE_STANDBY claim_after_s: 8 } }\n");
    return system.start(name, "coordinator", {"--config", coordinator_config, "--override", replication});
  }

  void start_calibration() {
    system.start_service("calibration", "calibration", "calibration.textproto",
                         "state_dir: \"" + system.log_dir() + "/state\"\n");
  }

  bool saw(const std::string& phase, uint32_t step, uint32_t seed_index = 0) const {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& p : progress) {
      if (p.phase() == phase && p.step() >= step && p.seed_index() == seed_index) return true;
    }
    return false;
  }

  pb::SceneCalibrationReport finish() {
    auto& coordinator = system.process("coordinator");
    const bool done = system.wait_for([&] { return !coordinator.running(); }, 300s, true);
    EXPECT_TRUE(done) << system.logs();
    EXPECT_EQ(coordinator.exit_code(), 0) << system.logs();
    return read_report();
  }

  std::string log_of(const std::string& process) const {
    std::ifstream in(system.log_dir() + "/" + process + ".log");
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }

  pb::SceneCalibrationReport read_report() const {
    std::ifstream in(system.log_dir() + "/reports/table1.json");
    std::ostringstream json;
    json << in.rdbuf();
    // The report's documented keys, as a consumer's script would read them.
    for (const char* key : {"\"experiment\": \"scene_calibration\"", "\"cubes_verified\"", "\"mean_offset_cm\"",
                            "\"sd_offset_cm\"", "\"mean_offset_arm_cm\"", "\"objects_disturbed\""}) {
      EXPECT_NE(json.str().find(key), std::string::npos) << key << " missing from table1.json";
    }
    pb::SceneCalibrationReport report;
    EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(json.str(), &report).ok()) << json.str();
    return report;
  }
};

void expect_calibration_helped(const pb::SceneCalibrationReport& report) {
  ASSERT_GE(report.rows_size(), 4) << report.DebugString();
  EXPECT_EQ(report.failed_seeds_size(), 0) << report.DebugString();
  EXPECT_EQ(report.seeds_completed(), static_cast<uint32_t>(report.seeds_size()));
  const double before = report.rows(0).mean_offset_cm();
  const double after = report.rows(3).mean_offset_cm();
  std::cout << "one seed: offset " << before << " cm before, " << report.rows(1).mean_offset_cm()
            << " cm after one cube, " << after << " cm after three (" << report.rows(3).update() << "); disturbed "
            << report.objects_disturbed() << "\n";
  EXPECT_GT(before, 1.5);
  // The ideal simulator's rigid rows measure 0.09 +- 0.01 cm (README, 5 seeds): 0.3 cm leaves room
  // for a seed's spread and fails when a change makes them paper-like (0.5 cm) or worse.
  EXPECT_LT(after, 0.3);
  EXPECT_LT(after, 0.5 * before);
  EXPECT_EQ(report.rows(3).update(), "rigid transformation");
  EXPECT_EQ(report.objects_disturbed(), 0u);
  EXPECT_EQ(report.collisions(), 0u);
}

TEST(SceneCalibration, TouchCorrectedExtrinsicsReduceTheOffsetOfEveryVisionCentroid) {
  Experiment experiment("scene_calibration");
  expect_calibration_helped(experiment.finish());
}

TEST(SceneCalibration, UnderTheRealityGapTheRigidRowIsPaperLikeNotIdeal) {
  // cubes_real: the camera, arm, finger and cube errors on (README, "The reality gap"), with this
  // project's protocol (spread order, the recognised model's centre) and the fingers' base values
  // measured again before each touch. Ten seeds, 5 cubes: after three cubes 0.53 +- 0.20 cm
  // against the world truth and 0.36 +- 0.11 cm in the arm's frame; touch 0.6 mm from the
  // arm-frame centres; none pushed. This test alone (3 cubes): 0.48 and 0.32 cm, touch 0.20 mm;
  // with three busy loops beside it 0.38 and 0.41 cm, 0.47 mm. Four cubes (the fourth fits the
  // camera scale; a sanitizer build beside it): row 3 0.55 and 0.39 cm, row 4 0.36 cm in the
  // arm's frame, scale 0.991. The paper's protocol: 0.60 cm in
  // the arm's frame. The bounds: the sources must reach the pipeline (world above 0.15 cm); the
  // arm frame must stay below the paper's protocol (0.55 cm), touch within a millimetre (the
  // balance-centred touch was 0.7-3.2 mm per seed). Before the base values were measured again,
  // CI's slower run of this test pushed two cubes (the drift runs with the wall clock).
  Experiment experiment("scene_calibration_reality_gap",
                        "seeds: 1\n  scene: \"cubes_real\"\n  vision_centroid: MODEL_CENTER", 0, 4);
  const pb::SceneCalibrationReport report = experiment.finish();
  ASSERT_GE(report.rows_size(), 5) << report.DebugString();
  ASSERT_EQ(report.runs_size(), 1);
  EXPECT_EQ(report.failed_seeds_size(), 0) << report.DebugString();
  const double before = report.rows(0).mean_offset_cm(), after = report.rows(3).mean_offset_cm();
  const double after_arm = report.rows(3).mean_offset_arm_cm();
  const double touch_arm_mm = report.runs(0).touch_error_arm_mm_mean();
  std::cout << "cubes_real seed 1: offset " << before << " cm before, " << after << " cm after three cubes ("
            << after_arm << " cm in the arm's frame); touch " << touch_arm_mm << " mm from the arm-frame centres\n";
  EXPECT_GT(before, 1.5);
  EXPECT_GT(after, 0.15);
  EXPECT_LT(after, 1.2);
  EXPECT_LT(after_arm, 0.55);
  EXPECT_GT(report.runs(0).arm_error_mm(), 1.0) << "the arm's kinematic error must be on";
  EXPECT_LT(touch_arm_mm, 1.0);
  EXPECT_EQ(report.rows(3).update(), "rigid transformation");
  // The fourth touch fits the camera scale too (shipped calibration config): seed 1's camera
  // has a focal error, so the scale is not 1; and it is a focal correction, not a runaway.
  EXPECT_EQ(report.rows(4).update(), "rigid + camera scale");
  const double scale = report.runs(0).camera_xy_scale();
  std::cout << "camera scale " << scale << ", row 4 " << report.rows(4).mean_offset_arm_cm()
            << " cm in the arm's frame\n";
  EXPECT_NE(scale, 1.0);
  EXPECT_NEAR(scale, 1.0, 0.05);
  EXPECT_LT(report.rows(4).mean_offset_arm_cm(), 0.55);
  EXPECT_EQ(report.runs(0).finger_base_failures(), 0u) << "every touch starts from measured base values";
  EXPECT_EQ(report.objects_disturbed(), 0u);
  EXPECT_EQ(report.collisions(), 0u);
}

TEST(SceneCalibration, RestartingTheCalibrationServiceMidwayLeavesTheResultWithinBounds) {
  Experiment experiment("scene_calibration_restart");
  // After the second cube is in, take the calibration service down hard and bring it back.
  ASSERT_TRUE(experiment.system.wait_for([&] { return experiment.saw("measured", 2); }, 240s))
      << experiment.system.logs();
  experiment.system.process("calibration").send_signal(SIGKILL);
  experiment.system.process("calibration").wait_for_exit(5s);
  experiment.start_calibration();
  expect_calibration_helped(experiment.finish());
}

TEST(SceneCalibration, KillingTheExplorationServiceMidGoalLeavesTheResultWithinBounds) {
  Experiment experiment("scene_calibration_exploration_restart");
  // After the first cube is in, wait for the second goal to be lowering the fingers to the table,
  // then kill the exploration service: the goal dies with it, the arm stops where it is.
  ASSERT_TRUE(experiment.system.wait_for([&] { return experiment.saw("measured", 1); }, 240s))
      << experiment.system.logs();
  const size_t before = [&] {
    std::lock_guard<std::mutex> lock(experiment.mutex);
    return experiment.exploration_feedback.size();
  }();
  ASSERT_TRUE(experiment.system.wait_for(
      [&] {
        std::lock_guard<std::mutex> lock(experiment.mutex);
        for (size_t i = before; i < experiment.exploration_feedback.size(); ++i) {
          if (experiment.exploration_feedback[i].phase() == "descend") return true;
        }
        return false;
      },
      120s))
      << experiment.system.logs();
  experiment.system.process("exploration").send_signal(SIGKILL);
  ASSERT_TRUE(experiment.system.process("exploration").wait_for_exit(5s));
  experiment.system.start_service("exploration", "exploration", "exploration.textproto");
  const pb::SceneCalibrationReport report = experiment.finish();
  expect_calibration_helped(report);
  ASSERT_EQ(report.runs_size(), 1);
  EXPECT_EQ(report.runs(0).searches_failed(), 0u);  // the killed goal was sent again, not given up
}

TEST(SceneCalibration, KillingTheCoordinatorMidSeedStillReportsEverySeed) {
  Experiment experiment("scene_calibration_coordinator_restart", "seeds: [7, 8]");
  // During the second seed, after its first cube is in, kill the coordinator and start it again:
  // it must skip seed 7 (persisted), run seed 8 again from its start with goal ids its
  // predecessor never used, and report both seeds.
  ASSERT_TRUE(experiment.system.wait_for([&] { return experiment.saw("measured", 1, 1); }, 300s))
      << experiment.system.logs();
  experiment.system.process("coordinator").send_signal(SIGKILL);
  ASSERT_TRUE(experiment.system.process("coordinator").wait_for_exit(5s));
  {
    std::lock_guard<std::mutex> lock(experiment.mutex);
    experiment.progress.clear();
  }
  experiment.start_coordinator();
  const pb::SceneCalibrationReport report = experiment.finish();
  expect_calibration_helped(report);
  ASSERT_EQ(report.runs_size(), 2) << report.DebugString();
  EXPECT_EQ(report.runs(0).seed(), 7u);
  EXPECT_EQ(report.runs(1).seed(), 8u);
  EXPECT_EQ(report.runs(1).attempts(), 2u) << "the try the first coordinator died in counts";
  // From the report, not the progress topic: progress is latched with depth 1, so a subscriber
  // that matches the new coordinator late sees only its latest line, never the "skipped" one.
  EXPECT_TRUE(report.runs(0).carried_over()) << "seed 7 was not carried over from the state file";
  EXPECT_FALSE(report.runs(1).carried_over());
}

TEST(SceneCalibration, AStandbyCoordinatorFinishesTheJobOfAKilledActiveAndTheNextFindsItDone) {
  // Three ACTIVE_STANDBY coordinators. The active one is killed in seed 8 (after its first cube):
  // a standby takes over, skips seed 7 (persisted), runs seed 8 again and exits 0 when the job is
  // done; the last one then takes over from it, finds the job's end and exits 0 without running
  // it; so does a fourth started after all of them have exited.
  Experiment experiment("scene_calibration_coordinator_standby", "seeds: [7, 8]", 3);
  const std::vector<std::string> replicas = {"coordinator_0", "coordinator_1", "coordinator_2"};
  ASSERT_TRUE(experiment.system.wait_for([&] { return experiment.saw("measured", 1, 1); }, 300s))
      << experiment.system.logs();
  const auto acted = [&](const std::string& name) {
    return experiment.log_of(name).find("is now the active replica") != std::string::npos;
  };
  const auto active = std::find_if(replicas.begin(), replicas.end(), acted);
  ASSERT_NE(active, replicas.end()) << experiment.system.logs();
  ASSERT_EQ(std::count_if(replicas.begin(), replicas.end(), acted), 1) << experiment.system.logs();
  experiment.system.process(*active).send_signal(SIGKILL);
  ASSERT_TRUE(experiment.system.process(*active).wait_for_exit(5s));

  std::vector<std::string> others;
  for (const auto& name : replicas)
    if (name != *active) others.push_back(name);
  ASSERT_TRUE(experiment.system.wait_for(
      [&] {
        return !experiment.system.process(others[0]).running() && !experiment.system.process(others[1]).running();
      },
      300s, true))
      << experiment.system.logs();
  int finished_the_job = 0, found_it_done = 0;
  for (const auto& name : others) {
    EXPECT_EQ(experiment.system.process(name).exit_code(), 0) << name << "\n" << experiment.system.logs();
    const std::string log = experiment.log_of(name);
    const bool ran = log.find("Table I") != std::string::npos, done = log.find("nothing to run") != std::string::npos;
    EXPECT_NE(ran, done) << name << " must either finish the job or find it done:\n" << log;
    finished_the_job += ran;
    found_it_done += done;
  }
  EXPECT_EQ(finished_the_job, 1);
  EXPECT_EQ(found_it_done, 1);

  const pb::SceneCalibrationReport report = experiment.read_report();
  expect_calibration_helped(report);
  ASSERT_EQ(report.runs_size(), 2) << report.DebugString();
  EXPECT_TRUE(report.runs(0).carried_over()) << "seed 7 was not carried over from the killed replica's state";
  EXPECT_EQ(report.runs(1).attempts(), 2u) << "the try the killed replica died in counts";
  // The job's end stays for a successor; the progress stores are gone.
  EXPECT_TRUE(std::ifstream(experiment.system.log_dir() + "/state/job_done.textproto").good());
  EXPECT_FALSE(std::ifstream(experiment.system.log_dir() + "/state/experiment.state.textproto").good());

  // A replica that comes back after the whole group has gone (a restart policy, a later `up`)
  // hears no active one, claims, and must not run the job again either.
  auto& late = experiment.start_coordinator_replica("coordinator_late");
  ASSERT_TRUE(experiment.system.wait_for([&] { return !late.running(); }, 60s, true)) << experiment.system.logs();
  EXPECT_EQ(late.exit_code(), 0);
  const std::string late_log = experiment.log_of("coordinator_late");
  EXPECT_NE(late_log.find("nothing to run"), std::string::npos) << late_log;
  EXPECT_EQ(late_log.find("Table I"), std::string::npos) << late_log;
}

}  // namespace
}  // namespace proxfusion
