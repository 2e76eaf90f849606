// Table II across every service over loopback DDS: robot_sim (the cubes, then the YCB mug with
// the same robot), camera_capture, artag_extrinsics, perception, finger_sensing, calibration,
// exploration and the coordinator, each its real executable. One seed: a Table I seed on the
// cubes corrects the extrinsics, then the merged 360° cloud and two trials of vision,
// find_handle, and the grasp that turns the cup for the next trial.
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "proxfusion/testing/test_system.h"
#include "report.pb.h"

namespace proxfusion {
namespace {

using namespace std::chrono_literals;

TEST(HandleExperiment, TwoTrialsFindTheHandleTurnTheCupAndMergeTheFingersCloudWithTheCameras) {
  testing::TestSystem system("handle_experiment");
  const std::string dir = system.log_dir();
  system.start_experiment_services();
  const std::string config = system.write_file("coordinator.textproto", R"(
service { instance: "test" }
run_scene_calibration: false
scene_calibration {
  cubes_to_verify: 3
  cube_size: 0.025
  tag_pose_position { x: 0.55 y: 0.0 z: 0.25 }
  home_position { x: 0.30 y: 0.42 z: 0.32 }
  goal_timeout_s: 60
  cube_labels: "wooden_cube"
}
handle_search {
  seeds: 3
  trials_per_seed: 2
  calibrate_first: true
  vision_frames: 3
  cup_labels: "025_mug"
  merged_cloud: true
}
exit_when_done: true
report_dir: ")" + dir + R"(/reports"
state_dir: ")" + dir + R"(/state"
)");
  auto& coordinator = system.start("coordinator", "coordinator", {"--config", config});
  ASSERT_TRUE(system.wait_for([&] { return !coordinator.running(); }, 500s, true)) << system.logs();
  EXPECT_EQ(coordinator.exit_code(), 0) << system.logs();

  std::ifstream in(dir + "/reports/table2.json");
  std::ostringstream json;
  json << in.rdbuf();
  for (const char* key : {"\"experiment\": \"handle_search\"", "\"sensor_data\"", "\"found_percent\"",
                          "\"paper_percent\"", "\"grasp_success_percent\"", "\"records\""}) {
    EXPECT_NE(json.str().find(key), std::string::npos) << key << " missing from table2.json";
  }
  pb::HandleSearchReport report;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json.str(), &report).ok()) << json.str();
  std::cout << json.str().substr(0, 1500) << "\n";
  ASSERT_EQ(report.trials(), 2u);
  EXPECT_EQ(report.failed_trials(), 0u) << report.DebugString();
  ASSERT_EQ(report.calibrations_size(), 1);
  EXPECT_TRUE(report.calibrations(0).failure().empty()) << report.calibrations(0).failure();
  EXPECT_LT(report.calibrations(0).offset_after_cm(), 0.8);
  ASSERT_GE(report.rows_size(), 3);
  EXPECT_EQ(report.rows(1).sensor_data(), "Proximity");
  // The proximity row measures 94 % per trial in the main job (README, Table II: 30 of 32; 93 of
  // 102 before two fixes; the misses come when vision's axis of the cup is more than about 1.2 cm
  // off), so both of two trials found fails about one run in eight: the bound is one of two, and
  // every handle the fingers reported is grasped and turned. A find_handle that stops working
  // finds neither.
  EXPECT_GE(report.rows(1).found(), 1u) << report.DebugString();
  EXPECT_GE(report.grasps_attempted(), report.rows(1).found()) << report.DebugString();
  EXPECT_EQ(report.grasps_succeeded(), report.grasps_attempted()) << report.DebugString();
  // A scan brushes the cup in the trials where find_handle turns about an axis far off the
  // body's (the main job: 1 of 32, 4 of 102; one of this test's two trials under the sanitizers,
  // 2026-12-22, where it also missed the handle): at most one of two, never both.
  EXPECT_LE(report.objects_disturbed(), 1u) << report.DebugString();
  for (const auto& t : report.records()) {
    EXPECT_NEAR(t.turn_measured_deg(), t.turn_requested_deg(), 5.0) << "trial " << t.trial();
  }
  ASSERT_TRUE(report.has_merged_cloud());
  const auto& m = report.merged_cloud();
  ASSERT_TRUE(m.failure().empty()) << m.failure();
  EXPECT_GT(m.finger_points(), 100u);
  EXPECT_LE(m.finger_distance_mean_mm(), 3.0);
  EXPECT_GT(m.finger_points_on_handle(), 0u);
  EXPECT_GT(m.camera_points(), 500u);
  EXPECT_LT(m.camera_distance_mean_after_mm(), m.camera_distance_mean_before_mm());
  EXPECT_TRUE(std::ifstream(dir + "/reports/merged_cloud.pcd").good());
  EXPECT_TRUE(std::ifstream(dir + "/reports/merged_cloud.png").good());
  EXPECT_TRUE(std::ifstream(dir + "/reports/table2_bearings.png").good());
}

}  // namespace
}  // namespace proxfusion
