// The occluded search across every service over loopback DDS: robot_sim (the basket with the
// salt shaker on its floor), camera_capture, artag_extrinsics and perception (the basket's box
// from the camera), finger_sensing, exploration (search_region) and the coordinator, each its
// real executable. One search: the shaker found by the fingers, nothing pushed.
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "proxfusion/testing/test_system.h"
#include "report.pb.h"

namespace proxfusion {
namespace {

using namespace std::chrono_literals;

TEST(OccludedSearch, OneSearchOfTheBasketFindsTheShakerWithoutPushingAnything) {
  testing::TestSystem system("occluded_search");
  const std::string dir = system.log_dir();
  system.start_experiment_services();
  // One Table I seed on the cubes first (3 cubes), as the main job does: through the raw AR-tag
  // extrinsics the basket's box is ~3 cm off, more than the region's 1 cm margin.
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
occluded_search {
  calibrate_first: true
  scenes { scene: "basket" seeds: [2] }
}
exit_when_done: true
report_dir: ")" + dir + R"(/reports"
state_dir: ")" + dir + R"(/state"
)");
  auto& coordinator = system.start("coordinator", "coordinator", {"--config", config});
  ASSERT_TRUE(system.wait_for([&] { return !coordinator.running(); }, 400s, true)) << system.logs();
  EXPECT_EQ(coordinator.exit_code(), 0) << system.logs();

  std::ifstream in(dir + "/reports/occluded_search.json");
  std::ostringstream json;
  json << in.rdbuf();
  pb::OccludedSearchReport report;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json.str(), &report).ok()) << json.str();
  ASSERT_EQ(report.searches(), 1u) << json.str();
  EXPECT_EQ(report.failed_searches(), 0u) << json.str();
  ASSERT_EQ(report.records_size(), 1);
  const auto& record = report.records(0);
  EXPECT_EQ(record.region_source(), "vision");
  EXPECT_LT(record.region_error_cm(), 1.0);
  ASSERT_TRUE(report.has_calibration());
  EXPECT_LT(report.calibration().offset_after_cm(), 0.8);
  EXPECT_GE(record.descents(), 8u);
  ASSERT_EQ(record.targets_size(), 1);
  EXPECT_TRUE(record.targets(0).found()) << record.DebugString();
  EXPECT_LT(record.targets(0).position_error_cm(), 2.0);
  EXPECT_EQ(record.targets(0).reported_label(), "salt_shaker");
  EXPECT_EQ(record.false_detections(), 0u);
  EXPECT_EQ(record.objects_disturbed(), 0u);
  EXPECT_EQ(record.collisions(), 0u);
  std::cout << json.str().substr(0, 1200) << "\n";
}

}  // namespace
}  // namespace proxfusion
