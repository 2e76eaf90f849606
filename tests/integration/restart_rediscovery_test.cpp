// A service killed hard (SIGKILL: no DDS goodbye, shared-memory ports and segments left behind)
// and started again must be reachable again by the peers that stayed up, in both directions,
// well before the dead participant's lease (Fast DDS default 20 s) expires. This is what the
// launcher's and docker-compose's restarts rely on.
#include <gtest/gtest.h>

#include <csignal>
#include <map>

#include "proxfusion/testing/test_system.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion {
namespace {

using namespace std::chrono_literals;
namespace ids = proxfusion_msgs::msg;

TEST(RestartRediscovery, AServiceKilledAndRestartedAnswersItsPeerAgain) {
  testing::TestSystem system("restart_rediscovery");
  const std::string state = "state_dir: \"" + system.log_dir() + "/state\"\n";
  system.start_service("calibration", "calibration", "calibration.textproto", state);
  auto& node = system.node();
  std::map<std::string, ids::CalibrationResult> results;
  Subscription result_sub = node.subscribe<ids::CalibrationResult>(
      "rt/calibration/result", qos::kCommand, [&](const ids::CalibrationResult& r) { results[r.goal_id()] = r; },
      SubscribeOptions{64});
  Publisher<ids::CalibrationGoal> goal_pub = node.advertise<ids::CalibrationGoal>("rt/calibration/goal", qos::kCommand);
  // Latched traffic both ways, as in the system: raw extrinsics in (the AR-tag service's), the
  // calibration status out; every restarted instance gets the first and re-publishes the second.
  Publisher<geometry_msgs::msg::TransformStamped> raw_pub =
      node.advertise<geometry_msgs::msg::TransformStamped>("rt/artag/extrinsics", qos::kLatched);
  geometry_msgs::msg::TransformStamped raw;
  raw.header().frame_id("base_link");
  raw.child_frame_id("camera_color_optical_frame");
  raw.transform().rotation().w(1.0);
  raw.transform().translation().x(1.0);
  raw_pub.publish(raw);
  size_t statuses = 0;
  Subscription status_sub = node.subscribe<ids::CalibrationStatus>("rt/calibration/status", qos::kLatched,
                                                                   [&](const ids::CalibrationStatus&) { ++statuses; });

  int goal_counter = 0;
  // Sends RECOMPUTE goals until one is answered (a goal written while the peer's reader is not
  // matched yet is lost by design: volatile QoS); returns the seconds it took.
  const auto round_trip = [&]() -> double {
    const auto start = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - start < 15s) {
      ids::CalibrationGoal goal;
      goal.goal_id("rediscovery-" + std::to_string(++goal_counter));
      goal.command(ids::CalibrationGoal_Constants::RECOMPUTE);
      goal_pub.publish(goal);
      if (system.wait_for([&] { return results.count(goal.goal_id()) > 0; }, 500ms)) {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      }
    }
    return -1.0;
  };

  ASSERT_GE(round_trip(), 0.0) << system.logs();
  for (int restart = 1; restart <= 5; ++restart) {
    system.process("calibration").send_signal(SIGKILL);
    ASSERT_TRUE(system.process("calibration").wait_for_exit(5s));
    system.start_service("calibration", "calibration", "calibration.textproto", state);
    const size_t statuses_before = statuses;
    const double seconds = round_trip();
    EXPECT_TRUE(system.wait_for([&] { return statuses > statuses_before; }, 10s))
        << "no calibration status from restart " << restart;
    std::cout << "restart " << restart << ": answered after " << seconds << " s\n";
    ASSERT_GE(seconds, 0.0) << "no answer within 15 s of restart " << restart << "\n" << system.logs();
  }
}

}  // namespace
}  // namespace proxfusion
