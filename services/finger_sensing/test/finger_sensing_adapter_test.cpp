// The adapter over the in-process transport: pairing by stamp, unpairable and malformed samples
// counted, the state and point cloud it publishes, scans, the base-value command, the serial link
// through the service, and config checks.
#include <gtest/gtest.h>

#include <fstream>

#include "proxfusion/common/config.h"
#include "proxfusion/finger_sensing/convert.h"
#include "proxfusion/finger_sensing/finger_sensing_adapter.h"
#include "proxfusion/finger_sensing/sensor_model.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/msgs/validate.h"
#include "proxfusion/transport/fake_node.h"
#include "proxfusion/transport/qos.h"
#include "proxfusion/transport/service_main.h"
#include "pty.h"
#include "synthetic.h"

namespace proxfusion::finger_sensing {
namespace {

using namespace std::chrono_literals;
using proxfusion_msgs::msg::ArmState;
using proxfusion_msgs::msg::FingerCalibrationReply;
using proxfusion_msgs::msg::FingerCalibrationRequest;
using proxfusion_msgs::msg::FingerRawCounts;
using proxfusion_msgs::msg::FingerState;
using proxfusion_msgs::msg::GripperState;
using proxfusion_msgs::msg::ProximityScanReply;
using proxfusion_msgs::msg::ProximityScanRequest;

constexpr StampNs kMs = 1'000'000;
constexpr StampNs kT0 = 1000 * kNsPerSecond;  // simulated time starts somewhere

FingerRawCounts counts_msg(StampNs stamp, uint32_t sequence, const Counts& counts) {
  FingerRawCounts msg;
  msg.header(msgs::make_header(stamp, "fingers"));
  msg.sequence_number(sequence);
  for (int i = 0; i < kSensors; ++i) msg.counts()[i] = counts[i];
  return msg;
}

ArmState arm_msg(StampNs stamp, const Isometry3& X_BaseTool) {
  ArmState msg;
  msg.header(msgs::make_header(stamp, "base"));
  msg.tool_pose(msgs::to_pose(X_BaseTool));
  return msg;
}

GripperState gripper_msg(StampNs stamp, double width) {
  GripperState msg;
  msg.header(msgs::make_header(stamp, "base"));
  msg.width(width);
  return msg;
}

struct Rig {
  FakeBus bus;
  Executor executor;
  Diagnostics service_diagnostics, test_diagnostics;
  FakeNode service_node{bus, executor, service_diagnostics};
  FakeNode test_node{bus, executor, test_diagnostics};
  std::array<SensorModel, kSensors> models = draw_sensor_models(8);
  FingerCalibration calibration;
  pb::FingerSensingConfig config;
  std::unique_ptr<FingerSensingAdapter> adapter;

  Publisher<FingerRawCounts> counts_pub = test_node.advertise<FingerRawCounts>("rt/sim/finger/counts", qos::kState);
  Publisher<ArmState> arm_pub = test_node.advertise<ArmState>("rt/robot/arm/state", qos::kState);
  Publisher<GripperState> gripper_pub = test_node.advertise<GripperState>("rt/robot/gripper/state", qos::kState);
  Publisher<ProximityScanRequest> scan_pub =
      test_node.advertise<ProximityScanRequest>("rt/finger/scan/request", qos::kCommand);
  Publisher<FingerCalibrationRequest> calibration_pub =
      test_node.advertise<FingerCalibrationRequest>("rt/finger/calibration/request", qos::kCommand);
  std::vector<FingerState> states;
  std::vector<sensor_msgs::msg::PointCloud2> clouds;
  std::vector<ProximityScanReply> scan_replies;
  std::vector<FingerCalibrationReply> calibration_replies;
  Subscription state_sub, points_sub, scan_sub, calibration_sub;

  explicit Rig(bool start = true) {
    for (int i = 0; i < kSensors; ++i) calibration.sensors[i] = calibration_of(models[i]);
    state_sub = test_node.subscribe<FingerState>(
        "rt/finger/state", qos::kState, [this](const FingerState& s) { states.push_back(s); }, SubscribeOptions{10000});
    points_sub = test_node.subscribe<sensor_msgs::msg::PointCloud2>(
        "rt/finger/proximity_points", qos::kSensor,
        [this](const sensor_msgs::msg::PointCloud2& c) { clouds.push_back(c); }, SubscribeOptions{10000});
    scan_sub = test_node.subscribe<ProximityScanReply>(
        "rt/finger/scan/reply", qos::kLatchedLarge, [this](const ProximityScanReply& r) { scan_replies.push_back(r); });
    calibration_sub = test_node.subscribe<FingerCalibrationReply>(
        "rt/finger/calibration/reply", qos::kCommand,
        [this](const FingerCalibrationReply& r) { calibration_replies.push_back(r); });
    if (start) this->start();
  }
  void start(const std::string& state_path = {}) {
    adapter = std::make_unique<FingerSensingAdapter>(service_node, config, calibration, state_path);
  }
  bool spin_until(const std::function<bool()>& done, std::chrono::milliseconds timeout = 2s) {
    return executor.spin_until(done, timeout, 1ms);
  }
  void spin() {
    executor.spin_until([] { return false; }, 20ms, 1ms);
  }
  uint64_t counter(const std::string& name) const { return service_diagnostics.value(name); }
  Counts base_counts() const {
    Counts counts;
    for (int i = 0; i < kSensors; ++i) counts[i] = static_cast<uint32_t>(models[i].c);
    return counts;
  }
};

Isometry3 tool_at(double x) { return robot::tool_pose_pointing_down(Vector3(x, 0.0, 0.3), 0.0); }

TEST(FingerSensingAdapter, PairsEachSampleWithTheArmAndGripperStateAtItsStamp) {
  Rig rig;
  // The sample comes first; the states that bracket it later, in bursts.
  rig.counts_pub.publish(counts_msg(kT0 + 5 * kMs, 1, rig.base_counts()));
  rig.arm_pub.publish(arm_msg(kT0, tool_at(0.40)));
  rig.gripper_pub.publish(gripper_msg(kT0, 0.04));
  rig.spin();
  EXPECT_TRUE(rig.states.empty()) << "published before the state after its stamp arrived";
  rig.arm_pub.publish(arm_msg(kT0 + 10 * kMs, tool_at(0.50)));
  rig.arm_pub.publish(arm_msg(kT0 + 20 * kMs, tool_at(0.60)));  // the latest: not the one to use
  rig.gripper_pub.publish(gripper_msg(kT0 + 10 * kMs, 0.06));
  ASSERT_TRUE(rig.spin_until([&] { return rig.states.size() == 1; }));
  const FingerState& state = rig.states[0];
  EXPECT_EQ(msgs::to_stamp(state.header().stamp()), kT0 + 5 * kMs);
  EXPECT_EQ(state.header().frame_id(), "base");
  EXPECT_EQ(state.sequence_number(), 1u);
  EXPECT_NEAR(state.gripper_width(), 0.05, 1e-12);
  const auto expected = robot::sensor_poses(robot::GripperGeometry{}, tool_at(0.45), 0.05);
  for (int i = 0; i < kSensors; ++i) {
    EXPECT_TRUE(msgs::to_eigen(state.s()[i]).isApprox(expected[i], 1e-9)) << i;
    EXPECT_FALSE(state.valid()[i]);
    EXPECT_TRUE(std::isinf(state.x()[i]));
    EXPECT_FALSE(state.sai()[i]);
    EXPECT_EQ(state.raw()[i], rig.base_counts()[i]);
  }
  const StampNs arm_stamp = msgs::to_stamp(state.arm_stamp());
  EXPECT_TRUE(arm_stamp == kT0 || arm_stamp == kT0 + 10 * kMs);
  EXPECT_EQ(rig.counter("states/published"), 1u);
}

TEST(FingerSensingAdapter, CountsSamplesThatCannotBePaired) {
  Rig rig(false);
  rig.config.mutable_pairing()->set_max_wait_s(0.05);
  rig.start();
  rig.arm_pub.publish(arm_msg(kT0 + 100 * kMs, tool_at(0.4)));
  rig.gripper_pub.publish(gripper_msg(kT0 + 100 * kMs, 0.04));
  rig.spin();
  // Older than every state kept.
  rig.counts_pub.publish(counts_msg(kT0 + 50 * kMs, 1, rig.base_counts()));
  rig.spin();
  EXPECT_EQ(rig.counter("unpaired/before_history"), 1u);
  // Between two arm states 0.3 s apart (max_state_gap 0.1 s).
  rig.counts_pub.publish(counts_msg(kT0 + 250 * kMs, 2, rig.base_counts()));
  rig.arm_pub.publish(arm_msg(kT0 + 400 * kMs, tool_at(0.4)));
  rig.gripper_pub.publish(gripper_msg(kT0 + 400 * kMs, 0.04));
  rig.spin();
  EXPECT_EQ(rig.counter("unpaired/gap"), 1u);
  // The arm stops publishing: samples that waited more than max_wait (50 ms of host time here)
  // are given up when the next one arrives.
  for (uint32_t k = 0; k < 40; ++k) {
    rig.counts_pub.publish(counts_msg(kT0 + 410 * kMs + k * 10 * kMs, 3 + k, rig.base_counts()));
  }
  rig.spin();
  EXPECT_EQ(rig.counter("unpaired/timeout"), 0u) << "waited 20 ms only";
  rig.executor.spin_until([] { return false; }, 80ms);  // the time the timeout is about
  rig.counts_pub.publish(counts_msg(kT0 + 900 * kMs, 50, rig.base_counts()));
  rig.spin();
  EXPECT_EQ(rig.counter("unpaired/timeout"), 40u);
  EXPECT_TRUE(rig.states.empty());
  EXPECT_EQ(rig.adapter->pairing_stats().paired, 0u);
}

TEST(FingerSensingAdapter, CountsMalformedSamplesAndKeepsGoing) {
  Rig rig;
  Counts bad = rig.base_counts();
  bad[4] = 70000;  // the board is 16-bit
  rig.counts_pub.publish(counts_msg(kT0, 1, bad));
  rig.counts_pub.publish(counts_msg(0, 2, rig.base_counts()));  // no stamp
  ArmState nan_pose = arm_msg(kT0, tool_at(0.4));
  nan_pose.tool_pose().position().x(std::nan(""));
  rig.arm_pub.publish(nan_pose);
  ArmState zero_quaternion = arm_msg(kT0, tool_at(0.4));
  zero_quaternion.tool_pose().orientation(geometry_msgs::msg::Quaternion{});
  zero_quaternion.tool_pose().orientation().w(0.0);
  rig.arm_pub.publish(zero_quaternion);
  rig.gripper_pub.publish(gripper_msg(kT0, -0.01));
  rig.gripper_pub.publish(gripper_msg(kT0, std::nan("")));
  rig.spin();
  EXPECT_EQ(rig.counter("malformed/rt/sim/finger/counts"), 2u);
  EXPECT_EQ(rig.counter("malformed/rt/robot/arm/state"), 2u);
  EXPECT_EQ(rig.counter("malformed/rt/robot/gripper/state"), 2u);
  // Good input after the bad is processed as usual.
  rig.arm_pub.publish(arm_msg(kT0, tool_at(0.4)));
  rig.gripper_pub.publish(gripper_msg(kT0, 0.04));
  rig.counts_pub.publish(counts_msg(kT0, 3, rig.base_counts()));
  ASSERT_TRUE(rig.spin_until([&] { return rig.states.size() == 1; }));
  EXPECT_EQ(rig.states[0].sequence_number(), 3u);
}

TEST(FingerSensingAdapter, CountsSequenceGapsDuplicatesAndOutOfOrderSamples) {
  Rig rig;
  rig.arm_pub.publish(arm_msg(kT0, tool_at(0.4)));
  rig.gripper_pub.publish(gripper_msg(kT0, 0.04));
  rig.arm_pub.publish(arm_msg(kT0 + 90 * kMs, tool_at(0.4)));
  rig.gripper_pub.publish(gripper_msg(kT0 + 90 * kMs, 0.04));
  rig.counts_pub.publish(counts_msg(kT0 + 10 * kMs, 1, rig.base_counts()));
  rig.counts_pub.publish(counts_msg(kT0 + 20 * kMs, 2, rig.base_counts()));
  rig.counts_pub.publish(counts_msg(kT0 + 20 * kMs, 2, rig.base_counts()));  // duplicate
  rig.counts_pub.publish(counts_msg(kT0 + 60 * kMs, 6, rig.base_counts()));  // 3 lost
  rig.counts_pub.publish(counts_msg(kT0 + 30 * kMs, 7, rig.base_counts()));  // stamp went back
  ASSERT_TRUE(rig.spin_until([&] { return rig.states.size() == 3; }));
  rig.spin();
  EXPECT_EQ(rig.states.size(), 3u);
  EXPECT_EQ(rig.counter("sim/duplicate_frames"), 1u);
  EXPECT_EQ(rig.counter("sim/sequence_gaps"), 1u);
  EXPECT_EQ(rig.counter("sim/lost_frames"), 3u);
  EXPECT_EQ(rig.counter("out_of_order/samples"), 1u);
}

TEST(FingerSensingAdapter, PublishesDistancesAndColouredPointsOfEachFinger) {
  Rig rig;
  const Isometry3 X_BaseTool = tool_at(0.5);
  const double width = 0.08;
  // A 2 cm wide box between the fingers, off centre: left pads 3.5 cm from it, right 2.5 cm.
  const testing::Box box{Vector3(0.505 - 0.01, -0.02, 0.0), Vector3(0.505 + 0.01, 0.02, 0.26), 1.0};
  std::mt19937_64 rng(3);
  for (int k = 0; k < 3; ++k) {
    const StampNs t = kT0 + k * 10 * kMs;
    rig.arm_pub.publish(arm_msg(t, X_BaseTool));
    rig.gripper_pub.publish(gripper_msg(t, width));
    rig.counts_pub.publish(
        counts_msg(t, k, testing::counts_for(rig.models, robot::GripperGeometry{}, X_BaseTool, width, {box}, rng)));
  }
  ASSERT_TRUE(rig.spin_until([&] { return rig.states.size() == 3 && rig.clouds.size() == 3; }));
  const auto poses = robot::sensor_poses(robot::GripperGeometry{}, X_BaseTool, width);
  const FingerState& state = rig.states.back();
  size_t expected_points = 0;
  for (int i = 0; i < kSensors; ++i) {
    const auto view = testing::view_of(box, poses[i]);
    EXPECT_EQ(state.valid()[i], view.has_value()) << i;
    if (!view) continue;
    ++expected_points;
    EXPECT_NEAR(state.x()[i], to_metres(view->distance_cm), 0.001) << i;
  }
  ASSERT_GT(expected_points, 4u);
  const sensor_msgs::msg::PointCloud2& cloud = rig.clouds.back();
  const char* required[] = {"x", "y", "z", "rgb", nullptr};
  EXPECT_EQ(msgs::validate_point_cloud(cloud, required), "");
  EXPECT_EQ(cloud.header().frame_id(), "base");
  EXPECT_EQ(msgs::to_stamp(cloud.header().stamp()), kT0 + 20 * kMs);
  ASSERT_EQ(cloud.width(), expected_points);
  const int x = msgs::field_offset(cloud, "x"), rgb = msgs::field_offset(cloud, "rgb");
  const int sensor = msgs::field_offset(cloud, "sensor"), finger = msgs::field_offset(cloud, "finger");
  ASSERT_TRUE(x >= 0 && rgb >= 0 && sensor >= 0 && finger >= 0);
  for (uint32_t k = 0; k < cloud.width(); ++k) {
    const uint8_t* p = cloud.data().data() + k * cloud.point_step();
    float xyz[3];
    uint32_t colour;
    std::memcpy(xyz, p + x, sizeof(xyz));
    std::memcpy(&colour, p + rgb, sizeof(colour));
    const int i = p[sensor];
    const bool left = i < 8;
    EXPECT_EQ(p[finger], left ? 0 : 1);
    EXPECT_EQ(colour, left ? 0xFF69B4u : 0x00FFFFu) << "pink left, cyan right (Fig. 2)";
    // On the face of the box it looks at.
    const double face_x = left ? box.min.x() : box.max.x();
    EXPECT_NEAR(xyz[0], face_x, 0.001) << "sensor " << i;
  }
}

TEST(FingerSensingAdapter, AccumulatesAScanBetweenStartAndStop) {
  Rig rig;
  const auto request = [&](const std::string& id, const std::string& scan, uint8_t action) {
    ProximityScanRequest r;
    r.request_id(id);
    r.scan_id(scan);
    r.action(action);
    rig.scan_pub.publish(r);
    const size_t before = rig.scan_replies.size();
    EXPECT_TRUE(rig.spin_until([&] { return rig.scan_replies.size() == before + 1; }));
    return rig.scan_replies.back();
  };
  const testing::Box box{Vector3(0.49, -0.02, 0.0), Vector3(0.51, 0.02, 0.26), 1.0};
  std::mt19937_64 rng(4);
  uint32_t sequence = 0;
  const auto feed = [&](int samples) {
    for (int k = 0; k < samples; ++k, ++sequence) {
      const StampNs t = kT0 + sequence * 10 * kMs;
      const Isometry3 X = robot::tool_pose_pointing_down(Vector3(0.5, 0.001 * sequence, 0.3), 0.0);
      rig.arm_pub.publish(arm_msg(t, X));
      rig.gripper_pub.publish(gripper_msg(t, 0.08));
      rig.counts_pub.publish(counts_msg(t, sequence, testing::counts_for(rig.models, {}, X, 0.08, {box}, rng)));
    }
    const size_t want = sequence;
    EXPECT_TRUE(rig.spin_until([&] { return rig.states.size() == want; }));
  };
  using namespace proxfusion_msgs::msg::ProximityScanRequest_Constants;
  feed(5);  // before any scan
  EXPECT_FALSE(request("r0", "", START).ok()) << "START needs a scan id";
  EXPECT_FALSE(request("r1", "nope", FETCH).ok());
  const ProximityScanReply started = request("r2", "mug", START);
  EXPECT_TRUE(started.ok());
  EXPECT_TRUE(started.active());
  EXPECT_EQ(started.request_id(), "r2");
  feed(10);
  const ProximityScanReply running = request("r3", "", FETCH);
  EXPECT_TRUE(running.ok());
  EXPECT_TRUE(running.active());
  EXPECT_EQ(running.sample_count(), 10u);
  size_t points_in_state = 0;
  for (size_t k = 5; k < 15; ++k) {
    for (int i = 0; i < kSensors; ++i) points_in_state += rig.states[k].valid()[i];
  }
  EXPECT_EQ(running.cloud().width(), points_in_state);
  EXPECT_GT(points_in_state, 40u);
  EXPECT_EQ(msgs::validate_point_cloud(running.cloud()), "");
  const ProximityScanReply stopped = request("r4", "mug", STOP);
  EXPECT_TRUE(stopped.ok());
  EXPECT_FALSE(stopped.active());
  EXPECT_EQ(stopped.cloud().width(), 0u) << "only FETCH carries the cloud";
  feed(5);  // after the stop: not added
  const ProximityScanReply fetched = request("r5", "mug", FETCH);
  EXPECT_EQ(fetched.sample_count(), 10u);
  EXPECT_EQ(fetched.cloud().width(), points_in_state);
  EXPECT_FALSE(request("r6", "other", FETCH).ok());
  EXPECT_FALSE(request("r7", "mug", 9).ok());
  EXPECT_EQ(rig.counter("malformed/rt/finger/scan/request"), 1u);
  EXPECT_EQ(rig.counter("requests/rejected"), 4u);
}

FingerCalibrationRequest base_request(const std::string& id, uint32_t samples, bool all = true) {
  FingerCalibrationRequest r;
  r.request_id(id);
  r.action(proxfusion_msgs::msg::FingerCalibrationRequest_Constants::MEASURE_BASE);
  r.samples(samples);
  for (int i = 0; i < kSensors; ++i) r.sensors()[i] = all || i == 3;
  return r;
}

TEST(FingerSensingAdapter, MeasuresTheBaseValuesOnRequestAndPersistsThem) {
  Rig rig(false);
  const std::string state_path = ::testing::TempDir() + "/finger_adapter_state.textproto";
  std::remove(state_path.c_str());
  rig.start(state_path);
  // The sensors' true base values moved since the calibration file was made.
  for (SensorModel& model : rig.models) model.c += 40.0;
  rig.calibration_pub.publish(base_request("b1", 0));  // 0: the configured default, 10
  rig.spin();
  EXPECT_TRUE(rig.calibration_replies.empty());
  rig.calibration_pub.publish(base_request("b2", 10));
  ASSERT_TRUE(rig.spin_until([&] { return rig.calibration_replies.size() == 1; }));
  EXPECT_FALSE(rig.calibration_replies[0].ok()) << "busy with b1";
  EXPECT_EQ(rig.calibration_replies[0].request_id(), "b2");
  std::mt19937_64 rng(5);
  for (uint32_t k = 0; k < 10; ++k) {
    Counts counts;
    for (int i = 0; i < kSensors; ++i) counts[i] = draw_count(rig.models[i], std::nullopt, rng);
    rig.counts_pub.publish(counts_msg(kT0 + k * 10 * kMs, k, counts));  // no arm state needed
  }
  ASSERT_TRUE(rig.spin_until([&] { return rig.calibration_replies.size() == 2; }));
  const FingerCalibrationReply& reply = rig.calibration_replies[1];
  EXPECT_TRUE(reply.ok()) << reply.message();
  EXPECT_EQ(reply.request_id(), "b1");
  const FingerCalibration persisted = load_calibration_file(state_path);
  for (int i = 0; i < kSensors; ++i) {
    EXPECT_NEAR(reply.base()[i], rig.models[i].c, 10.0) << i;
    EXPECT_GT(reply.spread()[i], 1.0);
    EXPECT_DOUBLE_EQ(rig.adapter->processor().calibration().sensors[i].c, reply.base()[i]);
    EXPECT_DOUBLE_EQ(persisted.sensors[i].c, reply.base()[i]);
    EXPECT_DOUBLE_EQ(persisted.sensors[i].a, rig.calibration.sensors[i].a) << "a and b are kept";
  }
  EXPECT_EQ(rig.counter("calibration/base_measurements"), 1u);
}

TEST(FingerSensingAdapter, RejectsBadBaseRequestsAndTimesOut) {
  Rig rig(false);
  rig.config.mutable_base_measurement()->set_timeout_s(0.05);
  rig.start();
  FingerCalibrationRequest unknown = base_request("u", 10);
  unknown.action(7);
  rig.calibration_pub.publish(unknown);
  FingerCalibrationRequest none = base_request("none", 10);
  none.sensors(std::array<bool, kSensors>{});
  rig.calibration_pub.publish(none);
  rig.calibration_pub.publish(base_request("huge", 20000));
  ASSERT_TRUE(rig.spin_until([&] { return rig.calibration_replies.size() == 3; }));
  for (const auto& reply : rig.calibration_replies) EXPECT_FALSE(reply.ok()) << reply.request_id();
  EXPECT_EQ(rig.counter("malformed/rt/finger/calibration/request"), 1u);
  // No readings arrive: the request times out with an answer.
  rig.calibration_pub.publish(base_request("silent", 10));
  ASSERT_TRUE(rig.spin_until([&] { return rig.calibration_replies.size() == 4; }));
  EXPECT_FALSE(rig.calibration_replies[3].ok());
  EXPECT_NE(rig.calibration_replies[3].message().find("timed out"), std::string::npos);
  for (int i = 0; i < kSensors; ++i) {
    EXPECT_DOUBLE_EQ(rig.calibration_replies[3].base()[i], rig.calibration.sensors[i].c) << "unchanged";
  }
}

TEST(FingerSensingAdapter, SerialSamplesAreStampedOnArrivalAndPairedWithHostClockStates) {
  Rig rig(false);
  const std::string device = ::testing::TempDir() + "/finger_adapter_pty_" + std::to_string(getpid());
  testing::Pty pty(device);
  rig.config.set_link(pb::FingerSensingConfig::SERIAL);
  rig.config.mutable_serial()->set_device(device);
  rig.config.mutable_serial()->set_reconnect_period_s(0.05);
  rig.start();
  ASSERT_TRUE(rig.spin_until([&] { return rig.counter("serial/connects") == 1; }));
  pty.close_slave();
  // A real robot driver stamps its states with the host clock, like the serial link.
  rig.arm_pub.publish(arm_msg(wall_now_ns() - 50 * kMs, tool_at(0.4)));
  rig.gripper_pub.publish(gripper_msg(wall_now_ns() - 50 * kMs, 0.04));
  std::string line = "77";
  for (int i = 0; i < kSensors; ++i) line += " " + std::to_string(static_cast<uint32_t>(rig.models[i].c));
  pty.write_text(line + "\r\n");
  ASSERT_TRUE(rig.spin_until([&] { return rig.counter("serial/frames") == 1; }));
  rig.spin();
  EXPECT_TRUE(rig.states.empty()) << "waits for a state after its arrival";
  rig.arm_pub.publish(arm_msg(wall_now_ns(), tool_at(0.4)));
  rig.gripper_pub.publish(gripper_msg(wall_now_ns(), 0.04));
  ASSERT_TRUE(rig.spin_until([&] { return rig.states.size() == 1; }));
  EXPECT_EQ(rig.states[0].sequence_number(), 77u);
  EXPECT_EQ(rig.adapter->link().describe(), "serial " + device + " @ 115200 baud");
}

TEST(FingerSensingConfig, CoreDefaultsAreTheSchemaDefaults) {
  // One source of truth: the schema's defaults, mirrored by the core structs.
  const ContactSettings from_schema = contact_settings(pb::FingerContact());
  const ContactSettings core;
  EXPECT_EQ(from_schema.min_approach_span_m, core.min_approach_span_m);
  EXPECT_EQ(from_schema.post_contact_span_m, core.post_contact_span_m);
  EXPECT_EQ(from_schema.window_span_m, core.window_span_m);
  EXPECT_EQ(from_schema.window_knots, core.window_knots);
  EXPECT_EQ(from_schema.merge_distance_m, core.merge_distance_m);
  EXPECT_EQ(from_schema.slope_drop_ratio, core.slope_drop_ratio);
  EXPECT_EQ(from_schema.min_slope_fraction, core.min_slope_fraction);
  EXPECT_EQ(from_schema.max_slope_fraction, core.max_slope_fraction);
  EXPECT_EQ(from_schema.min_significance, core.min_significance);
  EXPECT_EQ(from_schema.release_margin_m, core.release_margin_m);
  EXPECT_EQ(from_schema.release_samples, core.release_samples);
  EXPECT_EQ(from_schema.retreat_reset_m, core.retreat_reset_m);
  EXPECT_EQ(from_schema.lateral_reset_m, core.lateral_reset_m);
  EXPECT_EQ(from_schema.refine_span_m, core.refine_span_m);
  EXPECT_EQ(from_schema.min_sample_snr, core.min_sample_snr);
  EXPECT_EQ(from_schema.min_knee_snr, core.min_knee_snr);
  EXPECT_EQ(from_schema.noise_sigma_counts, core.noise_sigma_counts);
  EXPECT_EQ(from_schema.noise_relative, core.noise_relative);
  const PairingSettings pairing = pairing_settings(pb::FingerPairing());
  const PairingSettings pairing_core;
  EXPECT_EQ(pairing.max_state_gap_ns, pairing_core.max_state_gap_ns);
  EXPECT_EQ(pairing.max_wait_ns, pairing_core.max_wait_ns);
  EXPECT_EQ(pairing.max_pending, pairing_core.max_pending);
  EXPECT_EQ(pairing.history_ns, pairing_core.history_ns);
  const SerialSettings serial = serial_settings(pb::FingerSerialLink());
  const SerialSettings serial_core;
  EXPECT_EQ(serial.baud, serial_core.baud);
  EXPECT_EQ(serial.reconnect_period_s, serial_core.reconnect_period_s);
  EXPECT_EQ(serial.silence_timeout_s, serial_core.silence_timeout_s);
  EXPECT_EQ(serial.max_line_length, serial_core.max_line_length);
}

struct Made {
  std::string error;
  std::shared_ptr<FingerSensingAdapter> adapter;
};

Made make_from(Rig& rig, const std::string& text, const std::string& config_path) {
  std::ofstream(config_path) << text;
  Made made;
  try {
    const ConfigFile file = ConfigFile::load(config_path, &rig.config);
    ServiceContext context{"finger_sensing",        "test",           config_path, rig.executor,
                           rig.service_diagnostics, rig.service_node, file};
    made.adapter = make_finger_sensing(context, rig.config);
  } catch (const ConfigError& error) {
    made.error = error.what();
  }
  return made;
}

TEST(FingerSensingConfig, TheServiceChecksWhatTheSchemaCannot) {
  Rig rig(false);
  const std::string dir = ::testing::TempDir();
  const std::string config_path = dir + "/finger_sensing_test_config.textproto";
  const std::string shipped_calibration =
      "calibration_file: \"" + std::string(PROXFUSION_SOURCE_DIR) + "/deploy/config/finger_calibration.textproto\"\n";
  Made made = make_from(rig, "link: SERIAL\n" + shipped_calibration, config_path);
  EXPECT_NE(made.error.find("serial.device"), std::string::npos) << made.error;
  made = make_from(rig, "link: SERIAL\nserial { device: \"/dev/null\" baud: 100000 }\n" + shipped_calibration,
                   config_path);
  EXPECT_NE(made.error.find("serial.baud"), std::string::npos) << made.error;
  made = make_from(rig, "pairing { history_s: 0.2 max_wait_s: 0.5 }\n" + shipped_calibration, config_path);
  EXPECT_NE(made.error.find("pairing.history_s"), std::string::npos) << made.error;
  made = make_from(rig, "calibration_file: \"missing.textproto\"\n", config_path);
  EXPECT_NE(made.error.find("missing.textproto"), std::string::npos) << made.error;
  // Relative to the config's folder; and the persisted state wins when it exists.
  FingerCalibration state = rig.calibration;
  state.sensors[5].c = 1234.0;
  save_calibration_file(state, dir + "/finger_state_test.textproto", {kCalibrationFileHeader});
  made = make_from(rig, shipped_calibration + "calibration_state_file: \"finger_state_test.textproto\"\n", config_path);
  ASSERT_TRUE(made.adapter) << made.error;
  EXPECT_DOUBLE_EQ(made.adapter->processor().calibration().sensors[5].c, 1234.0);
}

}  // namespace
}  // namespace proxfusion::finger_sensing
