// Two replicas of the calibration service in ACTIVE_STANDBY mode, over loopback DDS, sharing one
// state folder: one is active (answers goals, publishes the correction), the other waits. kill -9
// of the active one hands over to the standby, which starts from the persisted pairs; the killed
// one, started again as its restart policy would, rejoins as a standby and does not take over.
// Prints the handover times (kill -9 to: the standby's ACTIVE announcement, its first calibration
// status, its first answered goal).
#include <gtest/gtest.h>

#include <algorithm>
#include <csignal>
#include <map>
#include <optional>
#include <sstream>

#include "proxfusion/common/time.h"
#include "proxfusion/testing/test_system.h"
#include "proxfusion/topics.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion {
namespace {

using namespace std::chrono_literals;
namespace ids = proxfusion_msgs::msg;

const std::string kReplication = "service { replication { mode: ACTIVE_STANDBY } }\n";

// The replica name's pid ("<host>/<pid>-<random>").
int pid_of(const std::string& replica) { return std::atoi(replica.substr(replica.rfind('/') + 1).c_str()); }

TEST(ActiveStandby, KillingTheActiveCalibrationHandsOverToTheStandbyWithItsPersistedPairs) {
  testing::TestSystem system("active_standby");
  const std::string overrides = kReplication + "state_dir: \"" + system.log_dir() + "/state\"\n";
  auto& node = system.node();

  // Who announces what: the latest announcement of each replica.
  std::map<std::string, ids::LeadershipAnnouncement> announcements;
  std::map<std::string, StampNs> heard_ns;         // replica -> its latest announcement's arrival
  std::map<std::string, StampNs> first_active_ns;  // replica -> when its first ACTIVE was heard
  Subscription leadership_sub = node.subscribe<ids::LeadershipAnnouncement>(
      topics::kLeadership, qos::kSensor,
      [&](const ids::LeadershipAnnouncement& a) {
        if (a.group() != "calibration/default") return;
        announcements[a.replica()] = a;
        heard_ns[a.replica()] = steady_now_ns();
        if (a.role() == ids::LeadershipAnnouncement_Constants::ACTIVE && !first_active_ns.count(a.replica()))
          first_active_ns[a.replica()] = steady_now_ns();
      },
      SubscribeOptions{256});
  std::map<std::string, ids::CalibrationResult> results;
  Subscription result_sub = node.subscribe<ids::CalibrationResult>(
      topics::kCalibrationResult, qos::kCommand, [&](const ids::CalibrationResult& r) { results[r.goal_id()] = r; },
      SubscribeOptions{64});
  std::vector<std::pair<StampNs, ids::CalibrationStatus>> statuses;
  Subscription status_sub = node.subscribe<ids::CalibrationStatus>(
      topics::kCalibrationStatus, qos::kLatched,
      [&](const ids::CalibrationStatus& s) { statuses.emplace_back(steady_now_ns(), s); }, SubscribeOptions{64});
  Publisher<ids::CalibrationGoal> goal_pub =
      node.advertise<ids::CalibrationGoal>(topics::kCalibrationGoal, qos::kCommand);
  Publisher<geometry_msgs::msg::TransformStamped> raw_pub =
      node.advertise<geometry_msgs::msg::TransformStamped>(topics::kRawExtrinsics, qos::kLatched);
  geometry_msgs::msg::TransformStamped raw;
  raw.header().frame_id("base");
  raw.child_frame_id("camera_color_optical_frame");
  raw.transform().rotation().w(1.0);
  raw.transform().translation().x(1.0);
  raw_pub.publish(raw);

  system.start_service("calibration_a", "calibration", "calibration.textproto", overrides);
  system.start_service("calibration_b", "calibration", "calibration.textproto", overrides);

  // The active replica's name, once exactly one alive replica (heard within the 1 s lease)
  // announces ACTIVE and another STANDBY.
  const auto active_replica = [&]() -> std::string {
    std::string active;
    int standbys = 0;
    for (const auto& [name, a] : announcements) {
      if (steady_now_ns() - heard_ns[name] > from_seconds(1.0)) continue;  // gone (killed)
      if (a.role() == ids::LeadershipAnnouncement_Constants::ACTIVE) {
        if (!active.empty()) return "";  // two active
        active = name;
      } else if (a.role() == ids::LeadershipAnnouncement_Constants::STANDBY) {
        ++standbys;
      }
    }
    return standbys >= 1 ? active : "";
  };

  int goal_counter = 0;
  // Sends a goal until it is answered (a goal written before the server's reader matched is lost
  // by design); the result, or nothing within `timeout`.
  const auto call = [&](ids::CalibrationGoal goal,
                        std::chrono::seconds timeout) -> std::optional<ids::CalibrationResult> {
    goal.goal_id("standby-test/" + std::to_string(++goal_counter));
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      goal_pub.publish(goal);
      if (system.wait_for([&] { return results.count(goal.goal_id()) > 0; }, 200ms, /*allow_exits=*/true)) {
        return results[goal.goal_id()];
      }
    }
    return std::nullopt;
  };

  ASSERT_TRUE(system.wait_for([&] { return !active_replica().empty(); }, 20s)) << system.logs();
  ids::CalibrationGoal add;
  add.command(ids::CalibrationGoal_Constants::ADD_PAIRS);
  const double camera[3][3] = {{0.1, 0.0, 0.8}, {-0.1, 0.05, 0.9}, {0.0, -0.1, 1.0}};
  for (int i = 0; i < 3; ++i) {
    ids::CentroidPair pair;
    pair.object_id("cube_" + std::to_string(i));
    pair.vision_centroid_camera().x(camera[i][0]);
    pair.vision_centroid_camera().y(camera[i][1]);
    pair.vision_centroid_camera().z(camera[i][2]);
    pair.touch_centroid_base().x(camera[i][0] + 1.0 + 0.01);
    pair.touch_centroid_base().y(camera[i][1]);
    pair.touch_centroid_base().z(camera[i][2]);
    add.pairs().push_back(pair);
  }
  auto added = call(add, 15s);
  ASSERT_TRUE(added) << system.logs();
  EXPECT_EQ(added->pair_count(), 3u);

  std::vector<double> to_announce, to_status, to_answer;
  std::string active = active_replica();
  for (int round = 1; round <= 3; ++round) {
    ASSERT_FALSE(active.empty());
    const std::string victim =
        system.process("calibration_a").pid() == pid_of(active) ? "calibration_a" : "calibration_b";
    ASSERT_EQ(system.process(victim).pid(), pid_of(active)) << "the active replica is not one of ours: " << active;
    const size_t statuses_before = statuses.size();
    const StampNs killed = steady_now_ns();
    system.process(victim).send_signal(SIGKILL);
    ASSERT_TRUE(system.process(victim).wait_for_exit(5s));

    // The standby takes over: a new replica announces ACTIVE.
    std::string successor;
    ASSERT_TRUE(system.wait_for(
        [&] {
          for (const auto& [name, at] : first_active_ns)
            if (name != active && at > killed) successor = name;
          return !successor.empty();
        },
        15s, /*allow_exits=*/true))
        << "round " << round << ": no standby took over\n"
        << system.logs();
    to_announce.push_back(to_seconds(first_active_ns[successor] - killed));
    ASSERT_TRUE(system.wait_for([&] { return statuses.size() > statuses_before; }, 10s, true))
        << "round " << round << ": no calibration status from the new active replica\n"
        << system.logs();
    to_status.push_back(to_seconds(statuses[statuses_before].first - killed));
    EXPECT_EQ(statuses.back().second.pair_count(), 3u) << "the successor did not start from the persisted pairs";

    ids::CalibrationGoal recompute;
    recompute.command(ids::CalibrationGoal_Constants::RECOMPUTE);
    auto answered = call(recompute, 15s);
    ASSERT_TRUE(answered) << "round " << round << ": the new active replica answers no goal\n" << system.logs();
    to_answer.push_back(to_seconds(steady_now_ns() - killed));
    EXPECT_EQ(answered->pair_count(), 3u);

    // The killed replica comes back (as a restart policy would) and waits as a standby: it does
    // not take over from its successor.
    system.start_service(victim, "calibration", "calibration.textproto", overrides);
    const int restarted_pid = system.process(victim).pid();
    ASSERT_TRUE(system.wait_for(
        [&] {
          for (const auto& [name, a] : announcements)
            if (pid_of(name) == restarted_pid) return true;
          return false;
        },
        15s, true))
        << system.logs();
    system.wait_for([] { return false; }, 5s, true);  // past its claim delay (4 s)
    std::ostringstream heard;
    for (const auto& [name, a] : announcements)
      heard << "  " << name << " role " << int(a.role()) << " heard " << to_seconds(steady_now_ns() - heard_ns[name])
            << " s ago\n";
    EXPECT_EQ(active_replica(), successor) << "round " << round << ": the restarted replica took over\n"
                                           << heard.str() << system.logs();
    active = successor;
    std::cout << "round " << round << ": kill -9 of the active replica -> standby ACTIVE after " << to_announce.back()
              << " s, first status after " << to_status.back() << " s, goal answered after " << to_answer.back()
              << " s\n";
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  std::cout << "handover medians over " << to_announce.size() << " kills: ACTIVE " << median(to_announce)
            << " s, status " << median(to_status) << " s, goal answered " << median(to_answer) << " s\n";
  // Lease 1 s + the announce period + the service's start: well under a container restart.
  EXPECT_LT(median(to_announce), 2.5);
}

}  // namespace
}  // namespace proxfusion
