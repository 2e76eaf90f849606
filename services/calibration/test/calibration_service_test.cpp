#include "proxfusion/calibration/calibration_service.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>

#include "proxfusion/msgs/convert.h"
#include "proxfusion/transport/fake_node.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::calibration {
namespace {

using namespace std::chrono_literals;
namespace ids = proxfusion_msgs::msg;

// One calibration service on an in-process bus, with a test node beside it.
struct Running {
  Executor& executor;
  Diagnostics diagnostics;
  FakeNode node;
  pb::CalibrationConfig config;
  std::unique_ptr<ConfigFile> file;
  std::unique_ptr<ServiceContext> context;
  std::unique_ptr<CalibrationService> service;
  Running(FakeBus& bus, Executor& ex, const std::string& state_dir) : executor(ex), node(bus, ex, diagnostics) {
    file = std::make_unique<ConfigFile>(
        ConfigFile::parse("state_dir: \"" + state_dir + "\"\n", "calibration.textproto", &config));
    context = std::make_unique<ServiceContext>(
        ServiceContext{"calibration", "test", "calibration.textproto", executor, diagnostics, node, *file});
    service = std::make_unique<CalibrationService>(*context, config);
  }
};

struct Fixture {
  FakeBus bus;
  Executor executor;
  Diagnostics test_diagnostics;
  FakeNode test{bus, executor, test_diagnostics};
  std::string state_dir;
  Publisher<geometry_msgs::msg::TransformStamped> raw;
  Publisher<ids::CalibrationGoal> goals;
  std::vector<ids::CalibrationResult> results;
  std::optional<geometry_msgs::msg::TransformStamped> corrected;
  Subscription result_sub, corrected_sub;
  // The truth: camera at X_true; the AR tag says X_raw = E * X_true.
  Isometry3 X_true = make_pose_rpy(Vector3(1.25, 0.0, 0.65), -2.2, 0.0, 1.57);
  Isometry3 E = make_pose_rpy(Vector3(0.02, -0.015, 0.01), 0.02, -0.01, 0.08);
  std::vector<Vector3> cubes = {{0.45, -0.2, 0.0125}, {0.6, 0.15, 0.0125}, {0.7, -0.05, 0.0125}, {0.5, 0.2, 0.0125}};

  Fixture() {
    unsetenv("PROXFUSION_STATE_DIR");
    state_dir = std::string(::testing::TempDir()) + "/calibration_service_" + std::to_string(getpid()) + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::system(("rm -rf " + state_dir).c_str());
    raw = test.advertise<geometry_msgs::msg::TransformStamped>("rt/artag/extrinsics", qos::kLatched);
    goals = test.advertise<ids::CalibrationGoal>("rt/calibration/goal", qos::kCommand);
    result_sub = test.subscribe<ids::CalibrationResult>(
        "rt/calibration/result", qos::kCommand, [this](const ids::CalibrationResult& r) { results.push_back(r); });
    corrected_sub = test.subscribe<geometry_msgs::msg::TransformStamped>(
        "rt/calibration/extrinsics", qos::kLatched,
        [this](const geometry_msgs::msg::TransformStamped& t) { corrected = t; });
  }

  void publish_raw() {
    raw.publish(msgs::to_transform_stamped(E * X_true, 1000, "base", "camera_color_optical_frame"));
  }

  ids::CalibrationGoal add_pairs(const std::string& id, size_t count) {
    ids::CalibrationGoal goal;
    goal.goal_id(id);
    goal.command(ids::CalibrationGoal_Constants::ADD_PAIRS);
    for (size_t i = 0; i < count; ++i) {
      ids::CentroidPair pair;
      pair.object_id("cube_" + std::to_string(i));
      pair.vision_centroid_camera(msgs::to_point(X_true.inverse() * cubes[i]));
      pair.touch_centroid_base(msgs::to_point(cubes[i]));
      goal.pairs().push_back(pair);
    }
    return goal;
  }

  double corrected_error() const {
    const Isometry3 X = msgs::to_eigen(corrected->transform());
    double worst = 0;
    for (const auto& c : cubes) worst = std::max(worst, (X * (X_true.inverse() * c) - c).norm());
    return worst;
  }
};

TEST(CalibrationService, ThreePairsGiveARigidCorrectionThatRemovesTheError) {
  Fixture f;
  Running calibration(f.bus, f.executor, f.state_dir);
  f.publish_raw();
  f.goals.publish(f.add_pairs("g1", 3));
  ASSERT_TRUE(f.executor.spin_until([&] { return !f.results.empty() && f.corrected; }, 5s));
  EXPECT_EQ(f.results[0].status(), ids::GoalStatus_Constants::SUCCEEDED);
  EXPECT_EQ(f.results[0].update(), ids::CalibrationUpdate_Constants::RIGID_TRANSFORMATION);
  EXPECT_EQ(f.results[0].pair_count(), 3u);
  f.executor.spin_until([] { return false; }, 20ms);
  EXPECT_LT(f.corrected_error(), 1e-6);
}

TEST(CalibrationService, ARestartedServiceResumesWithTheSameCorrection) {
  Fixture f;
  double before = 0;
  {
    Running calibration(f.bus, f.executor, f.state_dir);
    f.publish_raw();
    f.goals.publish(f.add_pairs("g1", 4));
    ASSERT_TRUE(f.executor.spin_until([&] { return !f.results.empty(); }, 5s));
    f.executor.spin_until([] { return false; }, 20ms);
    before = f.corrected_error();
  }
  f.corrected.reset();
  // The bus still holds the raw extrinsics; a new instance restores the pairs from disk.
  Running restarted(f.bus, f.executor, f.state_dir);
  ASSERT_TRUE(f.executor.spin_until([&] { return f.corrected.has_value(); }, 5s));
  EXPECT_LT(f.corrected_error(), 1e-6);
  EXPECT_NEAR(f.corrected_error(), before, 1e-9);
}

TEST(CalibrationService, ARepeatedGoalIdGetsTheSameResultAndBadPairsAreRejected) {
  Fixture f;
  Running calibration(f.bus, f.executor, f.state_dir);
  f.publish_raw();
  f.goals.publish(f.add_pairs("same", 1));
  f.goals.publish(f.add_pairs("same", 1));
  ASSERT_TRUE(f.executor.spin_until([&] { return f.results.size() == 2; }, 5s));
  EXPECT_EQ(f.results[0].update(), f.results[1].update());
  EXPECT_EQ(calibration.diagnostics.value("goals/repeated"), 1u);
  auto bad = f.add_pairs("bad", 1);
  bad.pairs()[0].touch_centroid_base().x(std::nan(""));
  f.goals.publish(bad);
  ASSERT_TRUE(f.executor.spin_until([&] { return f.results.size() == 3; }, 5s));
  EXPECT_EQ(f.results[2].status(), ids::GoalStatus_Constants::REJECTED);
}

TEST(CalibrationService, ClearReturnsToTheRawExtrinsics) {
  Fixture f;
  Running calibration(f.bus, f.executor, f.state_dir);
  f.publish_raw();
  f.goals.publish(f.add_pairs("g1", 2));
  ids::CalibrationGoal clear;
  clear.goal_id("g2");
  clear.command(ids::CalibrationGoal_Constants::CLEAR);
  f.goals.publish(clear);
  ASSERT_TRUE(f.executor.spin_until([&] { return f.results.size() == 2; }, 5s));
  f.executor.spin_until([] { return false; }, 20ms);
  EXPECT_EQ(f.results[1].update(), ids::CalibrationUpdate_Constants::NONE);
  EXPECT_TRUE(msgs::to_eigen(f.corrected->transform()).isApprox(f.E * f.X_true, 1e-9));
}

}  // namespace
}  // namespace proxfusion::calibration
