// finger_sensing over loopback DDS, the REAL executable with the shipped config and calibration.
//
// The simulator is not available yet, so the test process plays its part (SyntheticWorld): for
// a known scene (a cube on a table) and a known tool trajectory it publishes what robot_sim will,
// at 100 Hz of simulated time: ArmState, GripperState and FingerRawCounts drawn from the sensor
// model of issue 6 with the constants of the calibration file the service loads.
//
// The scenarios only use a FingerWorld (move the hand, know the scene) and finger_sensing's
// outputs, so a simulator-driven variant is one more FingerWorld: start robot_sim with a scene
// holding the same cube, make move_to() send ArmCommand/GripperCommand and wait for the
// ArmState/GripperState that says the motion completed (plus hold_samples of FingerRawCounts),
// and run the same scenarios (see RobotSimWorld below).
#include <gtest/gtest.h>

#include <map>

#include "proxfusion/finger_sensing/calibration.h"
#include "proxfusion/finger_sensing/sensor_model.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/testing/test_system.h"
#include "proxfusion/transport/qos.h"
#include "proxfusion/transport/service_main.h"
#include "synthetic.h"

namespace proxfusion::finger_sensing {
namespace {

using namespace std::chrono_literals;
using proxfusion::testing::TestSystem;
using proxfusion_msgs::msg::FingerState;

/// The scene and the hand, as the scenarios see them.
class FingerWorld {
 public:
  virtual ~FingerWorld() = default;
  /// True once the world's publishers and finger_sensing's subscriptions have matched.
  virtual bool ready() const = 0;
  /// Puts the hand at X_BaseTool with the pads `width` apart before anything else happens, and
  /// returns once finger_sensing's states reach the test (its writers have matched our readers:
  /// discovery is not symmetric, and states published before are lost to us).
  virtual bool start_at(const Isometry3& X_BaseTool, double width) = 0;
  /// Moves the tool to X_BaseTool with the pads `width` apart, in a straight line at `speed`
  /// (m/s), returns once the motion completed and `hold_samples` sensor samples were taken there.
  virtual void move_to(const Isometry3& X_BaseTool, double width, double speed, int hold_samples) = 0;
  /// Waits until finger_sensing has published a state for every sample taken so far.
  virtual bool settle() = 0;
  /// Sensor samples taken so far.
  virtual size_t samples_taken() const = 0;
  /// The scene: the cube first, then the table (axis-aligned boxes in the base frame).
  virtual const std::vector<testing::Box>& scene() const = 0;
  const testing::Box& cube() const { return scene().front(); }
};

/// What finger_sensing publishes.
struct Observer {
  std::vector<FingerState> states;
  std::vector<sensor_msgs::msg::PointCloud2> clouds;
  std::vector<proxfusion_msgs::msg::ProximityScanReply> scan_replies;
  std::map<std::string, uint64_t> counters;  // from the service's heartbeat
  /// Sequence number of the newest state received, -1 before the first.
  int64_t last_sequence() const { return states.empty() ? -1 : static_cast<int64_t>(states.back().sequence_number()); }
  Subscription state_sub, points_sub, scan_sub, diagnostics_sub;
  Publisher<proxfusion_msgs::msg::ProximityScanRequest> scan_pub;

  explicit Observer(Node& node) {
    state_sub = node.subscribe<FingerState>(
        "rt/finger/state", qos::kState, [this](const FingerState& s) { states.push_back(s); },
        SubscribeOptions{100000});
    points_sub = node.subscribe<sensor_msgs::msg::PointCloud2>(
        "rt/finger/proximity_points", qos::kSensor,
        [this](const sensor_msgs::msg::PointCloud2& c) { clouds.push_back(c); }, SubscribeOptions{100000});
    scan_sub = node.subscribe<proxfusion_msgs::msg::ProximityScanReply>(
        "rt/finger/scan/reply", qos::kLatchedLarge,
        [this](const proxfusion_msgs::msg::ProximityScanReply& r) { scan_replies.push_back(r); });
    diagnostics_sub = node.subscribe<proxfusion_msgs::msg::ServiceDiagnostics>(
        kDiagnosticsTopic, qos::kLatched, [this](const proxfusion_msgs::msg::ServiceDiagnostics& d) {
          if (d.service() != "finger_sensing") return;
          for (const auto& c : d.counters()) counters[c.name()] = c.value();
        });
    scan_pub = node.advertise<proxfusion_msgs::msg::ProximityScanRequest>("rt/finger/scan/request", qos::kCommand);
  }
};

/// The test process as the simulator.
class SyntheticWorld : public FingerWorld {
 public:
  SyntheticWorld(TestSystem& system, Observer& observer, const FingerCalibration& calibration)
      : system_(system), observer_(observer) {
    for (int i = 0; i < kSensors; ++i) models_[i] = model_of(calibration.sensors[i]);
    Node& node = system.node();
    counts_pub_ = node.advertise<proxfusion_msgs::msg::FingerRawCounts>("rt/sim/finger/counts", qos::kState);
    arm_pub_ = node.advertise<proxfusion_msgs::msg::ArmState>("rt/robot/arm/state", qos::kState);
    gripper_pub_ = node.advertise<proxfusion_msgs::msg::GripperState>("rt/robot/gripper/state", qos::kState);
    // A 5 cm cube on the table, both of the reference reflectivity the calibration was made on
    // (on a darker surface Equation 1 reads farther: proximity depends on the surface, §III-B).
    boxes_ = {testing::Box{Vector3(0.475, -0.025, 0.0), Vector3(0.525, 0.025, 0.05), 1.0},
              testing::Box{Vector3(-1.0, -1.0, -0.05), Vector3(1.0, 1.0, 0.0), 1.0}};
  }

  bool ready() const override {
    return counts_pub_.matched_subscribers() > 0 && arm_pub_.matched_subscribers() > 0 &&
           gripper_pub_.matched_subscribers() > 0;
  }

  bool start_at(const Isometry3& X_BaseTool, double width) override {
    X_ = X_BaseTool;
    width_ = width;
    publish_states(tick_stamp(0) - kStateOffsetNs, X_, width_);
    // Samples at rest until one comes back as a state.
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (observer_.states.empty() && std::chrono::steady_clock::now() < deadline) {
      tick(X_, width_);
      settle(100ms);
    }
    return !observer_.states.empty();
  }

  void move_to(const Isometry3& X_BaseTool, double width, double speed, int hold_samples) override {
    const Isometry3 from = X_;
    const double from_width = width_;
    const double length =
        std::max((X_BaseTool.translation() - from.translation()).norm(), std::abs(width - from_width));
    const int steps = std::max(1, static_cast<int>(std::ceil(length / (speed * 0.01) - 1e-9)));
    for (int k = 1; k <= steps + hold_samples; ++k) {
      const double t = std::min(1.0, static_cast<double>(k) / steps);
      tick(interpolate(from, X_BaseTool, t), from_width + t * (width - from_width));
    }
  }

  bool settle() override { return settle(20s); }
  bool settle(std::chrono::milliseconds timeout) {
    // The last sample is paired once a state after it exists: the hand rests there.
    if (samples_ > 0 && states_published_ < samples_) {
      publish_states(tick_stamp(samples_ - 1) + kStateOffsetNs, X_, width_);
      states_published_ = samples_;
    }
    return system_.wait_for([&] { return observer_.last_sequence() + 1 >= static_cast<int64_t>(samples_); }, timeout);
  }

  const std::vector<testing::Box>& scene() const override { return boxes_; }
  size_t samples_taken() const override { return samples_; }

 private:
  static constexpr StampNs kTickNs = 10'000'000;
  // States are stamped between the count samples, so that pairing has to interpolate.
  static constexpr StampNs kStateOffsetNs = 4'000'000;
  static StampNs tick_stamp(size_t k) { return 5'000 * kNsPerSecond + static_cast<StampNs>(k) * kTickNs; }

  void publish_states(StampNs stamp, const Isometry3& X_BaseTool, double width) {
    proxfusion_msgs::msg::ArmState arm;
    arm.header(msgs::make_header(stamp, "base"));
    arm.tool_pose(msgs::to_pose(X_BaseTool));
    arm_pub_.publish(arm);
    proxfusion_msgs::msg::GripperState gripper;
    gripper.header(msgs::make_header(stamp, "base"));
    gripper.width(width);
    gripper_pub_.publish(gripper);
  }

  // One tick of simulated time: the sensors sample at the tick; the hand moves linearly from the
  // previous tick's pose, so the state 4 ms after the previous tick is 40 % of the way.
  void tick(const Isometry3& X_BaseTool, double width) {
    if (samples_ > 0 && states_published_ < samples_) {
      const double f = static_cast<double>(kStateOffsetNs) / kTickNs;
      publish_states(tick_stamp(samples_ - 1) + kStateOffsetNs, interpolate(X_, X_BaseTool, f),
                     width_ + f * (width - width_));
      states_published_ = samples_;
    }
    X_ = X_BaseTool;
    width_ = width;
    const Counts counts = testing::counts_for(models_, robot::GripperGeometry{}, X_, width_, boxes_, rng_);
    proxfusion_msgs::msg::FingerRawCounts msg;
    msg.header(msgs::make_header(tick_stamp(samples_), "fingers"));
    msg.sequence_number(static_cast<uint32_t>(samples_));
    for (int i = 0; i < kSensors; ++i) msg.counts()[i] = counts[i];
    counts_pub_.publish(msg);
    ++samples_;
    // Pace: reliable keep-last writers (depth 200) must not outrun the service.
    if (samples_ % 25 == 0) {
      system_.wait_for([&] { return observer_.last_sequence() + 100 >= static_cast<int64_t>(samples_); }, 20s);
    }
  }

  TestSystem& system_;
  Observer& observer_;
  std::array<SensorModel, kSensors> models_;
  std::mt19937_64 rng_{2024};
  Publisher<proxfusion_msgs::msg::FingerRawCounts> counts_pub_;
  Publisher<proxfusion_msgs::msg::ArmState> arm_pub_;
  Publisher<proxfusion_msgs::msg::GripperState> gripper_pub_;
  std::vector<testing::Box> boxes_;  // the cube first, then the table
  Isometry3 X_ = Isometry3::Identity();
  double width_ = 0.09;
  size_t samples_ = 0;
  size_t states_published_ = 0;  // samples followed by a state
};

// A simulator-driven variant adds here:
//   class RobotSimWorld : public FingerWorld { ... system.start_service("robot_sim", "robot_sim",
//   "robot_sim.textproto", "<scene with the cube>"); move_to() publishes ArmCommand and
//   GripperCommand and waits for ArmState.last_command_id / GripperState.last_command_id ... };
// and the same TESTs below with it in place of SyntheticWorld.

FingerCalibration shipped_calibration() {
  return load_calibration_file(proxfusion::testing::source_dir() + "/deploy/config/finger_calibration.textproto");
}

/// finger_sensing (the real executable, shipped config) and what the test sees of it.
struct System {
  TestSystem system{"finger_sensing"};
  std::unique_ptr<Observer> observer;

  System() {
    system.start_service("finger_sensing", "finger_sensing", "finger_sensing.textproto",
                         "service { instance: \"test\" heartbeat_period_s: 0.2 }");
    observer = std::make_unique<Observer>(system.node());
  }
  bool ready(const FingerWorld& world) {
    return system.wait_for(
        [&] {
          return world.ready() && observer->state_sub.matched_publishers() > 0 &&
                 observer->points_sub.matched_publishers() > 0 && observer->scan_pub.matched_subscribers() > 0;
        },
        30s);
  }
};

// Where the hand starts each scenario: pointing down beside the cube, pads 9 cm apart, the tips
// 1 cm above the table; the cube's -x face 1.5 cm from the left pads, its +x face 2.5 cm from the
// right pads (the tool 5 mm off the cube's centre along the closing axis).
constexpr double kWidth = 0.09;
constexpr double kToolHeight = 0.11;
Isometry3 beside_cube(double y) { return robot::tool_pose_pointing_down(Vector3(0.505, y, kToolHeight), 0.0); }

// Scenario: the hand comes to rest beside the cube; the sensors facing it report its distance.
void sensor_facing_a_cube_face_reports_its_distance(System& s, FingerWorld& world) {
  ASSERT_TRUE(s.ready(world)) << s.system.logs();
  ASSERT_TRUE(world.start_at(beside_cube(-0.15), kWidth)) << s.system.logs();
  world.move_to(beside_cube(0.0), kWidth, 0.05, 40);
  ASSERT_TRUE(world.settle()) << s.observer->states.size() << " of " << world.samples_taken() << "\n"
                              << s.system.logs();

  // The last 30 states are taken at rest beside the cube.
  const auto poses = robot::sensor_poses(robot::GripperGeometry{}, beside_cube(0.0), kWidth);
  const std::vector<FingerState>& states = s.observer->states;
  ASSERT_GE(states.size(), 30u);
  // Stated tolerance: every sample within 1.5 mm, the mean of 30 within 0.5 mm (the noise of the
  // model is ~0.1-0.3 mm of distance at 1-3 cm; the calibration fit adds ~0.5 mm at worst).
  int facing = 0;
  for (int i = 0; i < kSensors; ++i) {
    std::optional<SurfaceView> view;
    for (const testing::Box& box : world.scene()) {
      const auto v = testing::view_of(box, poses[i]);
      if (v && (!view || v->distance_cm < view->distance_cm)) view = v;
    }
    double sum = 0.0;
    for (size_t k = states.size() - 30; k < states.size(); ++k) {
      EXPECT_EQ(states[k].valid()[i], view.has_value()) << "sensor " << i;
      if (!view || !states[k].valid()[i]) continue;
      EXPECT_NEAR(states[k].x()[i], to_metres(view->distance_cm), 0.0015) << "sensor " << i;
      sum += states[k].x()[i];
    }
    if (!view) continue;
    ++facing;
    EXPECT_NEAR(sum / 30.0, to_metres(view->distance_cm), 0.0005) << "sensor " << i;
    std::cout << "sensor " << i << (robot::is_tip(i) ? " (tip, table)" : " (cube face)") << " at "
              << 10 * view->distance_cm << " mm: mean reported " << 1000 * sum / 30.0 << " mm\n";
  }
  EXPECT_EQ(facing, 8) << "sensors 4-6 and 12-14 face the cube, the tips the table";
  // The sensor poses are those of the model at the sample's time.
  for (int i = 0; i < kSensors; ++i) {
    EXPECT_TRUE(msgs::to_eigen(states.back().s()[i]).isApprox(poses[i], 1e-6)) << i;
  }
  ASSERT_TRUE(s.system.wait_for(
      [&] {
        return s.observer->counters.count("states/published") &&
               s.observer->counters["states/published"] == world.samples_taken();
      },
      10s))
      << s.system.logs();
  EXPECT_EQ(s.observer->counters["unpaired/gap"] + s.observer->counters["unpaired/timeout"] +
                s.observer->counters["unpaired/before_history"] + s.observer->counters["unpaired/overflow"],
            0u);
  EXPECT_EQ(s.observer->counters["sim/lost_frames"], 0u);
  EXPECT_EQ(s.observer->counters["dropped/rt/sim/finger/counts"], 0u);
}

struct CloudPoint {
  Vector3 p;
  int sensor;
  int finger;
};

std::vector<CloudPoint> points_of(const sensor_msgs::msg::PointCloud2& cloud) {
  std::vector<CloudPoint> out;
  for (uint32_t k = 0; k < cloud.width() * cloud.height(); ++k) {
    const uint8_t* p = cloud.data().data() + static_cast<size_t>(k) * cloud.point_step();
    float xyz[3];
    std::memcpy(xyz, p, sizeof(xyz));
    out.push_back({Vector3(xyz[0], xyz[1], xyz[2]), p[16], p[17]});
  }
  return out;
}

// Scenario: the hand passes along the cube, stop-and-go, inside a scan; every point lies on the
// face (or the table) it came from.
void points_of_a_finger_moved_along_a_cube_face_lie_on_the_face(System& s, FingerWorld& world) {
  ASSERT_TRUE(s.ready(world)) << s.system.logs();
  const testing::Box& cube = world.cube();
  ASSERT_TRUE(world.start_at(beside_cube(-0.06), kWidth)) << s.system.logs();
  world.move_to(beside_cube(-0.06), kWidth, 0.02, 5);
  ASSERT_TRUE(world.settle()) << s.system.logs();

  proxfusion_msgs::msg::ProximityScanRequest request;
  request.request_id("start");
  request.scan_id("face");
  request.action(proxfusion_msgs::msg::ProximityScanRequest_Constants::START);
  s.observer->scan_pub.publish(request);
  ASSERT_TRUE(s.system.wait_for([&] { return !s.observer->scan_replies.empty(); }, 10s)) << s.system.logs();
  ASSERT_TRUE(s.observer->scan_replies.back().ok());
  const int64_t before_scan = s.observer->last_sequence();

  // Along the face (base y), stop-and-go: 2 mm steps at 20 mm/s, each held for 3 samples.
  for (double y = -0.06; y < 0.06 - 1e-9; y += 0.002) world.move_to(beside_cube(y + 0.002), kWidth, 0.02, 3);
  ASSERT_TRUE(world.settle()) << s.system.logs();
  const size_t scan_states = static_cast<size_t>(s.observer->last_sequence() - before_scan);

  request.request_id("stop");
  request.action(proxfusion_msgs::msg::ProximityScanRequest_Constants::STOP);
  s.observer->scan_pub.publish(request);
  ASSERT_TRUE(s.system.wait_for([&] { return s.observer->scan_replies.back().request_id() == "stop"; }, 10s));
  request.request_id("fetch");
  request.action(proxfusion_msgs::msg::ProximityScanRequest_Constants::FETCH);
  s.observer->scan_pub.publish(request);
  ASSERT_TRUE(s.system.wait_for([&] { return s.observer->scan_replies.back().request_id() == "fetch"; }, 10s));
  const proxfusion_msgs::msg::ProximityScanReply& scan = s.observer->scan_replies.back();
  ASSERT_TRUE(scan.ok()) << scan.message();
  // The tips see the table all along: every sample of the scan contributed.
  EXPECT_EQ(scan.sample_count(), scan_states);

  // Stated tolerance: points on their plane within 1.5 mm, inside the face (+1 mm).
  size_t on_left_face = 0, on_right_face = 0, on_table = 0;
  for (const CloudPoint& point : points_of(scan.cloud())) {
    if (robot::is_tip(point.sensor)) {
      EXPECT_NEAR(point.p.z(), 0.0, 0.0015) << "tip " << point.sensor << " sees the table";
      ++on_table;
      continue;
    }
    const bool left = point.finger == 0;
    EXPECT_EQ(left, point.sensor < 8);
    EXPECT_NEAR(point.p.x(), left ? cube.min.x() : cube.max.x(), 0.0015) << "sensor " << point.sensor;
    EXPECT_GE(point.p.y(), cube.min.y() - 0.001);
    EXPECT_LE(point.p.y(), cube.max.y() + 0.001);
    EXPECT_GE(point.p.z(), cube.min.z() - 0.001);
    EXPECT_LE(point.p.z(), cube.max.z() + 0.001);
    (left ? on_left_face : on_right_face)++;
  }
  // 3 sensors a finger x (5 cm of face / 2 mm steps = 25 positions x 4 samples).
  EXPECT_GE(on_left_face, 250u);
  EXPECT_GE(on_right_face, 250u);
  EXPECT_GE(on_table, 2 * scan_states - 2);
  std::cout << "scan: " << scan.cloud().width() << " points from " << scan.sample_count() << " samples ("
            << on_left_face << " on the left face, " << on_right_face << " on the right face, " << on_table
            << " on the table)\n";

  // The per-sample clouds (best effort) agree with the states they came with.
  size_t streamed = 0;
  for (const auto& cloud : s.observer->clouds) {
    for (const CloudPoint& point : points_of(cloud)) {
      if (robot::is_tip(point.sensor)) continue;
      EXPECT_NEAR(point.p.x(), point.finger == 0 ? cube.min.x() : cube.max.x(), 0.0015);
      ++streamed;
    }
  }
  EXPECT_GT(streamed, 0u);
}

// ---- the test process plays the simulator

TEST(FingerSensingDds, ASensorFacingACubeFaceReportsItsDistance) {
  System s;
  SyntheticWorld world(s.system, *s.observer, shipped_calibration());
  sensor_facing_a_cube_face_reports_its_distance(s, world);
}

TEST(FingerSensingDds, TheProximityPointsOfAFingerMovedAlongACubeFaceLieOnTheFace) {
  System s;
  SyntheticWorld world(s.system, *s.observer, shipped_calibration());
  points_of_a_finger_moved_along_a_cube_face_lie_on_the_face(s, world);
}

// ---- with robot_sim (to add: a RobotSimWorld, see above)
//   TEST(FingerSensingWithSim, ASensorFacingACubeFaceReportsItsDistance) {
//     System s;
//     RobotSimWorld world(s.system, *s.observer);
//     sensor_facing_a_cube_face_reports_its_distance(s, world);
//   }

}  // namespace
}  // namespace proxfusion::finger_sensing
