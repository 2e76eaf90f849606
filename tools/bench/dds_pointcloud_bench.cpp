// DDS layer benchmark: a 640x480 XYZRGB PointCloud2 (16 bytes a point, 4.9 MB) sent between two
// processes on this machine through the project's Node and XML profiles, beside a memcpy of the
// same bytes measured in the same run.
//
//   dds_pointcloud_bench [--profile loopback] [--profiles FILE] [--samples 200] [--json FILE]
//
// Latency is one-way: the sender stamps each cloud with CLOCK_MONOTONIC (shared by all processes
// on the host) just before publish(); the receiver subtracts it on arrival in its callback.
// Sustained rate: bursts of 150 clouds at each rate; a rate is sustained when every cloud of the
// burst arrives.
#include <unistd.h>

#include <algorithm>
#include <climits>
#include <cstring>
#include <fstream>
#include <iostream>
#include <numeric>
#include <sstream>
#include <thread>

#include "proxfusion/common/config.h"
#include "proxfusion/common/time.h"
#include "proxfusion/launch/process.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/transport/dds_node.h"
#include "proxfusion/transport/qos.h"

namespace pf = proxfusion;
using namespace std::chrono_literals;

namespace {

constexpr uint32_t kWidth = 640, kHeight = 480, kPointStep = 16;
const char* kCloudTopic = "rt/bench/points";
const char* kControlTopic = "rt/bench/control";  // Time: sec = phase, nanosec = count sent; sec < 0: done

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t index = std::min(values.size() - 1, static_cast<size_t>(p * (values.size() - 1) + 0.5));
  return values[index];
}

std::string self_path() {
  char path[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", path, sizeof(path) - 1);
  path[n > 0 ? n : 0] = '\0';
  return path;
}

sensor_msgs::msg::PointCloud2 make_cloud() {
  sensor_msgs::msg::PointCloud2 cloud;
  const char* names[] = {"x", "y", "z", "rgb"};
  for (uint32_t i = 0; i < 4; ++i) {
    sensor_msgs::msg::PointField field;
    field.name(names[i]);
    field.offset(4 * i);
    field.datatype(sensor_msgs::msg::PointField_Constants::FLOAT32);
    field.count(1);
    cloud.fields().push_back(field);
  }
  cloud.width(kWidth);
  cloud.height(kHeight);
  cloud.point_step(kPointStep);
  cloud.row_step(kWidth * kPointStep);
  cloud.data().resize(static_cast<size_t>(kWidth) * kHeight * kPointStep);
  for (size_t i = 0; i < cloud.data().size(); ++i) cloud.data()[i] = static_cast<uint8_t>(i * 31);
  cloud.is_dense(false);
  return cloud;
}

// ------------------------------------------------------------------------------------ receiver
int run_receiver(const pf::DdsOptions& options, const std::string& out_path) {
  pf::Executor executor;
  pf::Diagnostics diagnostics;
  pf::DdsNode node(options, executor, diagnostics);
  std::map<int, std::vector<double>> latency_ms;  // by phase
  std::map<int, int> received;
  auto cloud_sub = node.subscribe<sensor_msgs::msg::PointCloud2>(
      kCloudTopic, pf::qos::kSensorLarge,
      [&](const sensor_msgs::msg::PointCloud2& cloud) {
        const double ms = pf::to_seconds(pf::steady_now_ns() - pf::msgs::to_stamp(cloud.header().stamp())) * 1e3;
        const int phase = std::atoi(cloud.header().frame_id().c_str());
        latency_ms[phase].push_back(ms);
        ++received[phase];
      },
      pf::SubscribeOptions{64});
  std::map<int, int> sent;
  bool done = false;
  auto control_sub = node.subscribe<builtin_interfaces::msg::Time>(kControlTopic, pf::qos::kCommand,
                                                                   [&](const builtin_interfaces::msg::Time& t) {
                                                                     if (t.sec() < 0)
                                                                       done = true;
                                                                     else
                                                                       sent[t.sec()] = static_cast<int>(t.nanosec());
                                                                   });
  // Ready when both readers are matched: tell the sender through a file it polls.
  executor.spin_until([&] { return cloud_sub.matched_publishers() > 0 && control_sub.matched_publishers() > 0; }, 30s);
  std::ofstream(out_path + ".ready") << "ready\n";
  executor.spin_until([&] { return done; }, 600s);
  // Late clouds of the last burst still in flight.
  executor.spin_until([] { return false; }, 500ms);
  std::ofstream out(out_path);
  for (const auto& [phase, values] : latency_ms) {
    out << phase << " " << sent[phase] << " " << received[phase];
    for (double v : values) out << " " << v;
    out << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  auto take = [&](const std::string& name, const std::string& fallback) {
    auto it = std::find(args.begin(), args.end(), name);
    if (it == args.end() || it + 1 == args.end()) return fallback;
    std::string value = *(it + 1);
    args.erase(it, it + 2);
    return value;
  };
  const std::string role = take("--role", "send");
  pf::DdsOptions options;
  options.log_peers = false;
  options.profiles_file = take("--profiles", std::string(PROXFUSION_SOURCE_DIR) + "/deploy/dds/profiles.xml");
  options.participant_profile = take("--profile", "loopback");
  options.domain_id = static_cast<uint32_t>(std::stoul(take("--domain", std::to_string(100 + getpid() % 100))));
  const int samples = std::stoi(take("--samples", "200"));
  const std::string json_path = take("--json", "");
  const std::string out_path = take("--out", "/tmp/proxfusion-dds-bench-" + std::to_string(getpid()) + ".txt");
  if (role == "receive") {
    options.participant_name = "bench/receiver";
    return run_receiver(options, out_path);
  }

  // Sender: start the receiver process, wait until it is matched.
  std::remove((out_path + ".ready").c_str());
  pf::launch::ProcessSpec spec{
      "receiver",
      self_path(),
      {"--role", "receive", "--profiles", options.profiles_file, "--profile", options.participant_profile, "--domain",
       std::to_string(options.domain_id), "--out", out_path},
      {},
      out_path + ".log",
      false};
  auto receiver = pf::launch::Process::spawn(spec);
  pf::Executor executor;
  pf::Diagnostics diagnostics;
  options.participant_name = "bench/sender";
  pf::DdsNode node(options, executor, diagnostics);
  auto cloud_pub = node.advertise<sensor_msgs::msg::PointCloud2>(kCloudTopic, pf::qos::kSensorLarge);
  auto control_pub = node.advertise<builtin_interfaces::msg::Time>(kControlTopic, pf::qos::kCommand);
  const bool ready = executor.spin_until([&] { return std::ifstream(out_path + ".ready").good(); }, 30s);
  if (!ready) {
    std::cerr << "receiver did not match within 30 s (log: " << spec.log_path << ")\n";
    return 1;
  }

  sensor_msgs::msg::PointCloud2 cloud = make_cloud();
  const size_t bytes = cloud.data().size();

  // memcpy of the same bytes, same run, two ways: into one destination that stays in the cache
  // (the fastest a copy can be here), and into one of 24 destinations in turn (118 MB, far more
  // than the cache), as a copy of a fresh frame into memory that is not cache-resident.
  std::vector<double> memcpy_ms, memcpy_cold_ms;
  {
    std::vector<uint8_t> destination(bytes);
    std::vector<std::vector<uint8_t>> destinations(24, std::vector<uint8_t>(bytes, 1));
    for (int i = 0; i < samples; ++i) {
      pf::StampNs start = pf::steady_now_ns();
      std::memcpy(destination.data(), cloud.data().data(), bytes);
      memcpy_ms.push_back(pf::to_seconds(pf::steady_now_ns() - start) * 1e3);
      auto& cold = destinations[i % destinations.size()];
      start = pf::steady_now_ns();
      std::memcpy(cold.data(), cloud.data().data(), bytes);
      memcpy_cold_ms.push_back(pf::to_seconds(pf::steady_now_ns() - start) * 1e3);
      destination[i % bytes] ^= cold[i % bytes];  // keep the copies observable
    }
  }

  // Where a sample's time goes outside the transport: CDR serialization and deserialization of the
  // same cloud in this process (each at least one pass over the 4.9 MB).
  std::vector<double> serialize_ms, deserialize_ms;
  for (int i = 0; i < 30; ++i) {
    const pf::StampNs t0 = pf::steady_now_ns();
    const std::vector<uint8_t> wire = pf::serialize_sample(pf::idl::type_info<sensor_msgs::msg::PointCloud2>(), &cloud);
    const pf::StampNs t1 = pf::steady_now_ns();
    auto back = pf::deserialize_sample(pf::idl::type_info<sensor_msgs::msg::PointCloud2>(), wire);
    const pf::StampNs t2 = pf::steady_now_ns();
    serialize_ms.push_back(pf::to_seconds(t1 - t0) * 1e3);
    deserialize_ms.push_back(pf::to_seconds(t2 - t1) * 1e3);
  }

  auto send_burst = [&](int phase, int count, double rate_hz) {
    cloud.header().frame_id(std::to_string(phase));
    const auto period = std::chrono::nanoseconds(static_cast<int64_t>(1e9 / rate_hz));
    auto next = std::chrono::steady_clock::now();
    for (int i = 0; i < count; ++i) {
      std::this_thread::sleep_until(next);
      next += period;
      cloud.header().stamp(pf::msgs::to_time(pf::steady_now_ns()));
      cloud_pub.publish(cloud);
    }
    builtin_interfaces::msg::Time marker;
    marker.sec(phase);
    marker.nanosec(static_cast<uint32_t>(count));
    control_pub.publish(marker);
  };
  // Warm-up (pools, page faults, discovery of the data path), not measured: phase 99.
  send_burst(99, 20, 10.0);
  // Phase 0: latency at 10 Hz (no queueing). Phases 1..: bursts at increasing rates.
  send_burst(0, samples, 10.0);
  const std::vector<double> rates = {30, 45, 60, 90, 120, 180};
  for (size_t k = 0; k < rates.size(); ++k) {
    send_burst(static_cast<int>(k + 1), 150, rates[k]);
    executor.spin_until([] { return false; }, 300ms);  // let the burst drain before the next
  }
  builtin_interfaces::msg::Time done;
  done.sec(-1);
  control_pub.publish(done);
  receiver->wait_for_exit(30s);

  std::ifstream in(out_path);
  std::map<int, std::vector<double>> latency;
  std::map<int, std::pair<int, int>> counts;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    int phase, sent, received;
    fields >> phase >> sent >> received;
    counts[phase] = {sent, received};
    double v;
    while (fields >> v) latency[phase].push_back(v);
  }
  const double memcpy_median = percentile(memcpy_ms, 0.5);
  const double memcpy_cold_median = percentile(memcpy_cold_ms, 0.5);
  const double median = percentile(latency[0], 0.5), p99 = percentile(latency[0], 0.99);
  double sustained = 0.0;
  std::ostringstream rate_rows;
  for (size_t k = 0; k < rates.size(); ++k) {
    const auto [sent, received] = counts[static_cast<int>(k + 1)];
    rate_rows << "  " << rates[k] << " Hz: " << received << "/" << sent << " received, median latency "
              << percentile(latency[static_cast<int>(k + 1)], 0.5) << " ms\n";
  }
  // The highest rate with no loss, when every lower rate was loss-free too.
  for (size_t k = 0; k < rates.size(); ++k) {
    const auto [sent, received] = counts[static_cast<int>(k + 1)];
    if (sent == 0 || received != sent) break;
    sustained = rates[k];
  }
  std::cout << "PointCloud2 " << kWidth << "x" << kHeight << " XYZRGB, " << bytes << " bytes, profile '"
            << options.participant_profile << "'\n"
            << "memcpy median: " << memcpy_median << " ms (cache-resident destination), " << memcpy_cold_median
            << " ms (destination not in cache)\n"
            << "one-way latency (10 Hz, " << latency[0].size() << "/" << counts[0].first << " received): median "
            << median << " ms, p99 " << p99 << " ms; median / memcpy: " << median / memcpy_median << " (cached), "
            << median / memcpy_cold_median << " (not cached)\n"
            << "sustained without loss: " << sustained << " Hz\n"
            << "in-process CDR serialize median " << percentile(serialize_ms, 0.5) << " ms, deserialize median "
            << percentile(deserialize_ms, 0.5) << " ms\n"
            << rate_rows.str();
  if (!json_path.empty()) {
    std::ofstream json(json_path);
    json << "{\"bytes\": " << bytes << ", \"profile\": \"" << options.participant_profile
         << "\", \"memcpy_median_ms\": " << memcpy_median << ", \"memcpy_uncached_median_ms\": " << memcpy_cold_median
         << ", \"latency_median_ms\": " << median << ", \"latency_p99_ms\": " << p99
         << ", \"latency_over_memcpy\": " << median / memcpy_median
         << ", \"latency_over_uncached_memcpy\": " << median / memcpy_cold_median
         << ", \"sustained_hz_without_loss\": " << sustained << "}\n";
  }
  std::remove(out_path.c_str());
  std::remove((out_path + ".ready").c_str());
  return 0;
}
