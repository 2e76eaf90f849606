// finger_sensing: sample in -> state out, latency and throughput (target: <= 1 ms median).
//
//   finger_sensing_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// The manual-time benchmarks also report per-sample percentiles (p50_us, p95_us, p99_us, max_us)
// as counters: the aggregates Google Benchmark prints are over repetitions, not over samples.
//
// Three levels, each a superset of the one before:
//   BM_Processor        the core alone: Equation 1, 16 contact detectors with full windows,
//                       the 16 sensor poses, per paired sample (a gripper closing stop-and-go on
//                       a box, every sensor in range).
//   BM_AdapterFakeNode  the service in-process: FingerRawCounts published on the in-process
//                       transport -> pairing -> processor -> FingerState received (and the
//                       proximity cloud published, a subscriber being there).
//   BM_DdsLoopback      the REAL finger_sensing executable over loopback DDS: the bench publishes
//                       ArmState, GripperState and FingerRawCounts and times until the FingerState
//                       of that sample arrives back (two DDS hops). BM_DdsLoopbackBurst: 150
//                       samples at once, time until the last state; items/s is the throughput.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>

#include "proxfusion/finger_sensing/finger_processor.h"
#include "proxfusion/finger_sensing/finger_sensing_adapter.h"
#include "proxfusion/finger_sensing/sensor_model.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/testing/test_system.h"
#include "proxfusion/transport/fake_node.h"
#include "proxfusion/transport/qos.h"

namespace pf = proxfusion;
namespace fs = proxfusion::finger_sensing;
using namespace std::chrono_literals;

namespace {

/// Per-sample latencies of a manual-time benchmark, reported as percentiles (microseconds):
/// the benchmark's own aggregates are over repetitions, not over samples.
struct Latencies {
  std::vector<double> us;
  void add(double seconds) { us.push_back(seconds * 1e6); }
  void report(benchmark::State& state) {
    if (us.empty()) return;
    std::sort(us.begin(), us.end());
    const auto at = [&](double p) {
      return us[std::min(us.size() - 1, static_cast<size_t>(p * (us.size() - 1) + 0.5))];
    };
    state.counters["p50_us"] = at(0.50);
    state.counters["p95_us"] = at(0.95);
    state.counters["p99_us"] = at(0.99);
    state.counters["max_us"] = us.back();
  }
};

constexpr pf::StampNs kTick = 10'000'000;
constexpr pf::StampNs kT0 = 5'000 * pf::kNsPerSecond;

struct Scene {
  std::array<fs::SensorModel, fs::kSensors> models = fs::draw_sensor_models(1);
  fs::FingerCalibration calibration;
  std::vector<fs::PairedSample> samples;

  // The gripper closing stop-and-go on a box between tall pads: every inner sensor sees the box,
  // the tips see the table, the contact detectors fill their windows and fire.
  Scene() {
    for (int i = 0; i < fs::kSensors; ++i) calibration.sensors[i] = fs::calibration_of(models[i]);
    const pf::Isometry3 X = pf::robot::tool_pose_pointing_down(pf::Vector3(0.5, 0.0, 0.11), 0.0);
    const double table_top = 0.0;
    std::mt19937_64 rng(2);
    const pf::robot::GripperGeometry geometry;
    std::vector<double> widths;
    for (double w = 0.09; w > 0.026;) {
      const double target = std::max(0.026, w - 0.002);
      while (w > target) widths.push_back(w = std::max(target, w - 0.0002));
      for (int k = 0; k < 5; ++k) widths.push_back(w);
    }
    for (size_t k = 0; k < widths.size(); ++k) {
      fs::PairedSample s;
      s.raw.stamp = kT0 + static_cast<pf::StampNs>(k) * kTick;
      s.raw.sequence = static_cast<uint32_t>(k);
      s.X_BaseTool = X;
      s.width = widths[k];
      s.arm_stamp = s.raw.stamp;
      const auto poses = pf::robot::sensor_poses(geometry, X, widths[k]);
      for (int i = 0; i < fs::kSensors; ++i) {
        // Inner sensors: a 3 cm box face; tips: the table.
        const double distance = pf::robot::is_tip(i) ? poses[i].translation().z() - table_top : 0.5 * widths[k] - 0.015;
        s.raw.counts[i] = fs::draw_count(models[i], fs::SurfaceView{fs::to_centimetres(distance), 0.5, 1.0}, rng);
      }
      samples.push_back(s);
    }
  }
};

const Scene& scene() {
  static const Scene instance;
  return instance;
}

void BM_Processor(benchmark::State& state) {
  const Scene& s = scene();
  auto processor = std::make_unique<fs::FingerProcessor>(fs::ProcessorSettings{}, s.calibration);
  fs::FingerReading reading;
  size_t k = 0;
  for (auto _ : state) {
    if (k == s.samples.size()) {
      state.PauseTiming();
      processor = std::make_unique<fs::FingerProcessor>(fs::ProcessorSettings{}, s.calibration);
      k = 0;
      state.ResumeTiming();
    }
    processor->process(s.samples[k++], &reading);
    benchmark::DoNotOptimize(reading);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Processor);

proxfusion_msgs::msg::FingerRawCounts counts_msg(const fs::PairedSample& s, pf::StampNs stamp, uint32_t sequence) {
  proxfusion_msgs::msg::FingerRawCounts msg;
  msg.header(pf::msgs::make_header(stamp, "fingers"));
  msg.sequence_number(sequence);
  for (int i = 0; i < fs::kSensors; ++i) msg.counts()[i] = s.raw.counts[i];
  return msg;
}
proxfusion_msgs::msg::ArmState arm_msg(const fs::PairedSample& s, pf::StampNs stamp) {
  proxfusion_msgs::msg::ArmState msg;
  msg.header(pf::msgs::make_header(stamp, "base"));
  msg.tool_pose(pf::msgs::to_pose(s.X_BaseTool));
  return msg;
}
proxfusion_msgs::msg::GripperState gripper_msg(const fs::PairedSample& s, pf::StampNs stamp) {
  proxfusion_msgs::msg::GripperState msg;
  msg.header(pf::msgs::make_header(stamp, "base"));
  msg.width(s.width);
  return msg;
}

/// The bench's side of the topics, on any Node.
struct Peer {
  pf::Publisher<proxfusion_msgs::msg::FingerRawCounts> counts;
  pf::Publisher<proxfusion_msgs::msg::ArmState> arm;
  pf::Publisher<proxfusion_msgs::msg::GripperState> gripper;
  pf::Subscription state_sub, points_sub;
  uint64_t states = 0;
  pf::StampNs last_stamp = 0;

  explicit Peer(pf::Node& node) {
    counts = node.advertise<proxfusion_msgs::msg::FingerRawCounts>("rt/sim/finger/counts", pf::qos::kState);
    arm = node.advertise<proxfusion_msgs::msg::ArmState>("rt/robot/arm/state", pf::qos::kState);
    gripper = node.advertise<proxfusion_msgs::msg::GripperState>("rt/robot/gripper/state", pf::qos::kState);
    state_sub = node.subscribe<proxfusion_msgs::msg::FingerState>(
        "rt/finger/state", pf::qos::kState,
        [this](const proxfusion_msgs::msg::FingerState& s) {
          ++states;
          last_stamp = pf::msgs::to_stamp(s.header().stamp());
        },
        pf::SubscribeOptions{100000});
    points_sub = node.subscribe<sensor_msgs::msg::PointCloud2>(
        "rt/finger/proximity_points", pf::qos::kSensor, [](const sensor_msgs::msg::PointCloud2&) {},
        pf::SubscribeOptions{100000});
  }
  /// States first (the sample pairs as soon as it arrives), then the counts.
  void send(const fs::PairedSample& s, pf::StampNs stamp, uint32_t sequence) {
    arm.publish(arm_msg(s, stamp));
    gripper.publish(gripper_msg(s, stamp));
    counts.publish(counts_msg(s, stamp, sequence));
  }
};

void BM_AdapterFakeNode(benchmark::State& state) {
  const Scene& s = scene();
  pf::FakeBus bus;
  pf::Executor executor;
  pf::Diagnostics service_diagnostics, bench_diagnostics;
  pf::FakeNode service_node(bus, executor, service_diagnostics);
  pf::FakeNode bench_node(bus, executor, bench_diagnostics);
  Peer peer(bench_node);
  fs::FingerSensingAdapter adapter(service_node, proxfusion::pb::FingerSensingConfig(), s.calibration);
  uint32_t sequence = 0;
  Latencies latencies;
  for (auto _ : state) {
    const fs::PairedSample& sample = s.samples[sequence % s.samples.size()];
    const pf::StampNs stamp = kT0 + static_cast<pf::StampNs>(sequence) * kTick;
    const uint64_t want = peer.states + 1;
    const auto start = std::chrono::steady_clock::now();
    peer.send(sample, stamp, sequence++);
    executor.spin_until([&] { return peer.states >= want; }, 1s, 1ms);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.SetIterationTime(seconds);
    latencies.add(seconds);
    if (peer.states < want) state.SkipWithError("no state");
  }
  latencies.report(state);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_AdapterFakeNode)->UseManualTime();

/// The real service on a DDS domain of its own (started once for the DDS benchmarks).
struct DdsService {
  pf::testing::TestSystem system{"finger_sensing_bench"};
  std::unique_ptr<Peer> peer;
  uint32_t sequence = 0;
  bool ok = false;
  DdsService() {
    system.start_service("finger_sensing", "finger_sensing", "finger_sensing.textproto",
                         "service { instance: \"bench\" log_level: \"warn\" }");
    peer = std::make_unique<Peer>(system.node());
    ok = system.wait_for(
        [&] {
          return peer->counts.matched_subscribers() && peer->arm.matched_subscribers() &&
                 peer->gripper.matched_subscribers() && peer->state_sub.matched_publishers();
        },
        30s);
    // Discovery is not symmetric: until the service's state writer has matched our reader, its
    // states are lost to us. Warm up with samples until one comes back.
    const auto deadline = std::chrono::steady_clock::now() + 30s;
    while (ok && peer->states == 0 && std::chrono::steady_clock::now() < deadline) {
      peer->send(scene().samples[0], next_stamp(), sequence++);
      system.wait_for([&] { return peer->states > 0; }, 100ms);
    }
    ok = ok && peer->states > 0;
  }
  pf::StampNs next_stamp() { return kT0 + static_cast<pf::StampNs>(sequence) * kTick; }
};

DdsService& dds_service() {
  static DdsService instance;
  return instance;
}

void BM_DdsLoopback(benchmark::State& state) {
  DdsService& dds = dds_service();
  if (!dds.ok) {
    state.SkipWithError("finger_sensing did not come up");
    return;
  }
  const Scene& s = scene();
  Latencies latencies;
  for (auto _ : state) {
    const fs::PairedSample& sample = s.samples[dds.sequence % s.samples.size()];
    const pf::StampNs stamp = dds.next_stamp();
    const auto start = std::chrono::steady_clock::now();
    dds.peer->send(sample, stamp, dds.sequence++);
    const bool got = dds.system.executor().spin_until([&] { return dds.peer->last_stamp == stamp; }, 2s,
                                                      std::chrono::microseconds(50));
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.SetIterationTime(seconds);
    latencies.add(seconds);
    if (!got) state.SkipWithError("no state within 2 s");
  }
  latencies.report(state);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_DdsLoopback)->UseManualTime()->Iterations(2000);

void BM_DdsLoopbackBurst(benchmark::State& state) {
  DdsService& dds = dds_service();
  if (!dds.ok) {
    state.SkipWithError("finger_sensing did not come up");
    return;
  }
  const Scene& s = scene();
  constexpr int kBurst = 150;  // under the reliable keep-last depth (200) of the state profile
  for (auto _ : state) {
    const uint64_t want = dds.peer->states + kBurst;
    const auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < kBurst; ++k) {
      dds.peer->send(s.samples[dds.sequence % s.samples.size()], dds.next_stamp(), dds.sequence);
      ++dds.sequence;
    }
    const bool got =
        dds.system.executor().spin_until([&] { return dds.peer->states >= want; }, 10s, std::chrono::microseconds(100));
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    if (!got) state.SkipWithError("the burst did not come back");
  }
  state.SetItemsProcessed(state.iterations() * kBurst);
}
BENCHMARK(BM_DdsLoopbackBurst)->UseManualTime()->Iterations(20);

}  // namespace

BENCHMARK_MAIN();
