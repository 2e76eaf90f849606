// DDS layer benchmark: one 640x480 camera frame between two processes on this machine through
// the project's Node and XML profiles, two ways, beside a memcpy of the same bytes measured in
// the same run:
//   old path: the XYZRGB PointCloud2 perception used to read (16 bytes a point, 4.9 MB), an
//             unbounded ROS type: serialised, carried by the participant's transports, decoded;
//   new path: the plain PlainRgbdFrame (depth 16UC1 + rgb8 + intrinsics, 1.5 MB) on the `frames`
//             QoS: the sender fills a sample lent by the writer (with data-sharing: in shared
//             memory) and publishes it without a copy. The receiver reads it three ways, each on
//             its own topic, one after the other:
//               frame          subscribe(): copied out of the writer's pool, then handed to the
//                              executor (what services did before subscribe_in_place);
//               in_place       subscribe_in_place(): read where the writer put it, handed to the
//                              executor (what perception and artag_extrinsics do);
//               in_place_mw    subscribe_in_place() on the middleware's thread: the transport
//                              alone, without the service's own hand-over.
//
//   dds_pointcloud_bench [--profile loopback] [--profiles FILE] [--samples 200] [--json FILE]
//                        [--paths cloud,frame,in_place,in_place_mw]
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
#include <mutex>
#include <numeric>
#include <set>
#include <sstream>
#include <thread>

#include "proxfusion/common/config.h"
#include "proxfusion/common/time.h"
#include "proxfusion/launch/process.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/msgs/plain_frame.h"
#include "proxfusion/transport/dds_node.h"
#include "proxfusion/transport/qos.h"

namespace pf = proxfusion;
using namespace std::chrono_literals;

namespace {

constexpr uint32_t kWidth = 640, kHeight = 480, kPointStep = 16;
const char* kCloudTopic = "rt/bench/points";
// The frame's three readings (see above): topic, and the phase numbers' base.
struct FrameReading {
  const char* name;
  const char* topic;
  int phase_base;
};
const FrameReading kFrameReadings[] = {{"frame", "rt/bench/frame", 100},
                                       {"in_place", "rt/bench/frame_in_place", 200},
                                       {"in_place_mw", "rt/bench/frame_in_place_mw", 300}};
// Phases: 0 latency at 10 Hz, 1..6 the rate bursts, 99 warm-up; the frame readings use the same
// numbers + their base.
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
int run_receiver(const pf::DdsOptions& options, const std::string& out_path, const std::string& frame_qos) {
  pf::Executor executor;
  pf::Diagnostics diagnostics;
  pf::DdsNode node(options, executor, diagnostics);
  // Written from the executor and from the middleware's thread (in_place_mw).
  std::mutex record_mutex;
  std::map<int, std::vector<double>> latency_ms;  // by phase
  std::map<int, int> received;
  std::map<int, int> torn;  // in place: samples the writer had reused by the end of the callback
  auto record = [&](int phase, pf::StampNs stamp, bool intact) {
    const double ms = pf::to_seconds(pf::steady_now_ns() - stamp) * 1e3;
    std::lock_guard<std::mutex> lock(record_mutex);
    latency_ms[phase].push_back(ms);
    ++received[phase];
    if (!intact) ++torn[phase];
  };
  // What a reader of the frame does with its bytes is not in the latency: the stamp is read
  // first, then (in place) the check that the bytes were still the writer's.
  std::vector<pf::Subscription> frame_subs;
  frame_subs.push_back(node.subscribe<proxfusion_msgs::msg::PlainRgbdFrame>(
      kFrameReadings[0].topic, frame_qos,
      [&](const proxfusion_msgs::msg::PlainRgbdFrame& frame) {
        record(std::atoi(frame.frame_id().data()), pf::msgs::stamp_of(frame), true);
      },
      pf::SubscribeOptions{64}));
  for (const bool on_middleware_thread : {false, true}) {
    pf::SubscribeOptions options{64};
    options.on_middleware_thread = on_middleware_thread;
    frame_subs.push_back(node.subscribe_in_place<proxfusion_msgs::msg::PlainRgbdFrame>(
        kFrameReadings[on_middleware_thread ? 2 : 1].topic, frame_qos,
        [&](const proxfusion_msgs::msg::PlainRgbdFrame& frame, const pf::SampleCheck& check) {
          const pf::StampNs stamp = pf::msgs::stamp_of(frame);
          const int phase = std::atoi(frame.frame_id().data());
          record(phase, stamp, check.intact());
        },
        options));
  }
  auto cloud_sub = node.subscribe<sensor_msgs::msg::PointCloud2>(
      kCloudTopic, pf::qos::kSensorLarge,
      [&](const sensor_msgs::msg::PointCloud2& cloud) {
        record(std::atoi(cloud.header().frame_id().c_str()), pf::msgs::to_stamp(cloud.header().stamp()), true);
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
  executor.spin_until(
      [&] {
        return cloud_sub.matched_publishers() > 0 && control_sub.matched_publishers() > 0 &&
               std::all_of(frame_subs.begin(), frame_subs.end(),
                           [](const pf::Subscription& sub) { return sub.matched_publishers() > 0; });
      },
      30s);
  std::ofstream(out_path + ".ready") << "ready\n";
  executor.spin_until([&] { return done; }, 600s);
  // Late clouds of the last burst still in flight.
  executor.spin_until([] { return false; }, 500ms);
  std::ofstream out(out_path);
  std::lock_guard<std::mutex> lock(record_mutex);
  for (const auto& [phase, values] : latency_ms) {
    out << phase << " " << sent[phase] << " " << received[phase] << " " << torn[phase];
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
  std::set<std::string> paths;
  {
    std::istringstream list(take("--paths", "cloud,frame,in_place,in_place_mw"));
    for (std::string name; std::getline(list, name, ',');) paths.insert(name);
  }
  // QoS profile of the frame path: `frames` (data-sharing on this host) or `frames_network` (the
  // transports, as a reader on another host gets them).
  const std::string frame_qos = take("--frame-qos", pf::qos::kFrames);
  const bool run_clouds = paths.count("cloud") > 0;
  std::vector<const FrameReading*> readings;  // the frame's readings to run, in kFrameReadings' order
  for (const FrameReading& reading : kFrameReadings) {
    if (paths.count(reading.name)) readings.push_back(&reading);
  }
  const bool run_frames = !readings.empty();
  const std::string out_path = take("--out", "/tmp/proxfusion-dds-bench-" + std::to_string(getpid()) + ".txt");
  if (role == "receive") {
    options.participant_name = "bench/receiver";
    return run_receiver(options, out_path, frame_qos);
  }

  // Sender: start the receiver process, wait until it is matched.
  std::remove((out_path + ".ready").c_str());
  pf::launch::ProcessSpec spec{
      "receiver",
      self_path(),
      {"--role", "receive", "--profiles", options.profiles_file, "--profile", options.participant_profile, "--domain",
       std::to_string(options.domain_id), "--out", out_path, "--frame-qos", frame_qos},
      {},
      out_path + ".log",
      false};
  auto receiver = pf::launch::Process::spawn(spec);
  pf::Executor executor;
  pf::Diagnostics diagnostics;
  options.participant_name = "bench/sender";
  pf::DdsNode node(options, executor, diagnostics);
  auto cloud_pub = node.advertise<sensor_msgs::msg::PointCloud2>(kCloudTopic, pf::qos::kSensorLarge);
  std::vector<pf::Publisher<proxfusion_msgs::msg::PlainRgbdFrame>> frame_pubs;
  for (const FrameReading& reading : kFrameReadings) {
    frame_pubs.push_back(node.advertise<proxfusion_msgs::msg::PlainRgbdFrame>(reading.topic, frame_qos));
  }
  auto control_pub = node.advertise<builtin_interfaces::msg::Time>(kControlTopic, pf::qos::kCommand);
  const bool ready = executor.spin_until([&] { return std::ifstream(out_path + ".ready").good(); }, 30s);
  if (!ready) {
    std::cerr << "receiver did not match within 30 s (log: " << spec.log_path << ")\n";
    return 1;
  }

  sensor_msgs::msg::PointCloud2 cloud = make_cloud();
  const size_t cloud_bytes = cloud.data().size();
  // The frame's payload as a camera delivers it: depth and colour images, filled into the lent
  // sample by one copy each (the camera's own work, before the stamp).
  const size_t depth_bytes = static_cast<size_t>(kWidth) * kHeight * 2,
               color_bytes = static_cast<size_t>(kWidth) * kHeight * 3;
  const size_t frame_bytes = depth_bytes + color_bytes;
  std::vector<uint8_t> depth_image(depth_bytes), color_image(color_bytes);
  for (size_t i = 0; i < depth_bytes; ++i) depth_image[i] = static_cast<uint8_t>(i * 7);
  for (size_t i = 0; i < color_bytes; ++i) color_image[i] = static_cast<uint8_t>(i * 13);

  // memcpy of the same bytes, same run, two ways: into one destination that stays in the cache
  // (the fastest a copy can be here), and into one of 24 destinations in turn (far more than the
  // cache), as a copy of a fresh frame into memory that is not cache-resident.
  struct CopyTimes {
    double cached_ms = 0, uncached_ms = 0;
  };
  auto time_memcpy = [&](size_t bytes) {
    std::vector<double> cached, uncached;
    std::vector<uint8_t> source(bytes, 3), destination(bytes);
    std::vector<std::vector<uint8_t>> destinations(24, std::vector<uint8_t>(bytes, 1));
    for (int i = 0; i < samples; ++i) {
      pf::StampNs start = pf::steady_now_ns();
      std::memcpy(destination.data(), source.data(), bytes);
      cached.push_back(pf::to_seconds(pf::steady_now_ns() - start) * 1e3);
      auto& cold = destinations[static_cast<size_t>(i) % destinations.size()];
      start = pf::steady_now_ns();
      std::memcpy(cold.data(), source.data(), bytes);
      uncached.push_back(pf::to_seconds(pf::steady_now_ns() - start) * 1e3);
      destination[static_cast<size_t>(i) % bytes] ^=
          cold[static_cast<size_t>(i) % bytes];  // keep the copies observable
    }
    return CopyTimes{percentile(cached, 0.5), percentile(uncached, 0.5)};
  };
  const CopyTimes cloud_copy = time_memcpy(cloud_bytes), frame_copy = time_memcpy(frame_bytes);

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

  int frames_lent = 0, frames_heap = 0;
  std::vector<double> fill_ms;
  auto send_cloud = [&](int phase) {
    cloud.header().frame_id(std::to_string(phase));
    cloud.header().stamp(pf::msgs::to_time(pf::steady_now_ns()));
    cloud_pub.publish(cloud);
  };
  auto send_frame = [&](const pf::Publisher<proxfusion_msgs::msg::PlainRgbdFrame>& frame_pub, int phase) {
    const pf::StampNs fill_start = pf::steady_now_ns();
    auto frame = frame_pub.loan();
    (frame.lent() ? frames_lent : frames_heap) += 1;
    frame->width(kWidth);
    frame->height(kHeight);
    frame->fx(570.3f);
    frame->fy(570.3f);
    frame->cx(319.5f);
    frame->cy(239.5f);
    frame->depth_scale_m(0.001f);
    const std::string id = std::to_string(phase);
    std::memset(frame->frame_id().data(), 0, frame->frame_id().size());
    std::memcpy(frame->frame_id().data(), id.data(), id.size());
    std::memcpy(frame->depth().data(), depth_image.data(), depth_bytes);
    std::memcpy(frame->color().data(), color_image.data(), color_bytes);
    const pf::StampNs now = pf::steady_now_ns();
    fill_ms.push_back(pf::to_seconds(now - fill_start) * 1e3);
    pf::msgs::set_stamp(*frame, now);
    frame_pub.publish(std::move(frame));
  };
  // `reading` null: the cloud.
  auto send_burst = [&](const FrameReading* reading, int phase, int count, double rate_hz) {
    const auto period = std::chrono::nanoseconds(static_cast<int64_t>(1e9 / rate_hz));
    auto next = std::chrono::steady_clock::now();
    for (int i = 0; i < count; ++i) {
      std::this_thread::sleep_until(next);
      next += period;
      if (reading)
        send_frame(frame_pubs[static_cast<size_t>(reading - kFrameReadings)], phase);
      else
        send_cloud(phase);
    }
    builtin_interfaces::msg::Time marker;
    marker.sec(phase);
    marker.nanosec(static_cast<uint32_t>(count));
    control_pub.publish(marker);
  };
  const std::vector<double> rates = {30, 45, 60, 90, 120, 180};
  std::vector<const FrameReading*> runs;  // null: the cloud
  if (run_clouds) runs.push_back(nullptr);
  runs.insert(runs.end(), readings.begin(), readings.end());
  for (const FrameReading* reading : runs) {
    const int base = reading ? reading->phase_base : 0;
    // Warm-up (pools, page faults, discovery of the data path), not measured: phase 99.
    send_burst(reading, base + 99, 20, 10.0);
    if (reading && reading == readings.front()) fill_ms.clear();
    // Phase 0: latency at 10 Hz (no queueing). Phases 1..: bursts at increasing rates.
    send_burst(reading, base, samples, 10.0);
    for (size_t k = 0; k < rates.size(); ++k) {
      send_burst(reading, base + static_cast<int>(k + 1), 150, rates[k]);
      executor.spin_until([] { return false; }, 300ms);  // let the burst drain before the next
    }
  }
  builtin_interfaces::msg::Time done;
  done.sec(-1);
  control_pub.publish(done);
  receiver->wait_for_exit(30s);

  std::ifstream in(out_path);
  std::map<int, std::vector<double>> latency;
  std::map<int, std::pair<int, int>> counts;
  std::map<int, int> torn;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    int phase, sent, received, torn_count;
    fields >> phase >> sent >> received >> torn_count;
    counts[phase] = {sent, received};
    torn[phase] = torn_count;
    double v;
    while (fields >> v) latency[phase].push_back(v);
  }

  struct PathResult {
    double median = 0, p99 = 0, sustained = 0;
    int received = 0, sent = 0, torn = 0;
    std::string rate_rows;
  };
  auto summarise = [&](int base) {
    PathResult r;
    r.median = percentile(latency[base], 0.5);
    r.p99 = percentile(latency[base], 0.99);
    r.received = static_cast<int>(latency[base].size());
    r.sent = counts[base].first;
    std::ostringstream rows;
    bool lossless_so_far = true;
    r.torn = torn[base];
    for (size_t k = 0; k < rates.size(); ++k) {
      const int phase = base + static_cast<int>(k + 1);
      const auto [sent, received] = counts[phase];
      r.torn += torn[phase];
      rows << "    " << rates[k] << " Hz: " << received << "/" << sent << " received, median latency "
           << percentile(latency[phase], 0.5) << " ms\n";
      // The highest rate with no loss, when every lower rate was loss-free too.
      lossless_so_far = lossless_so_far && sent > 0 && received == sent;
      if (lossless_so_far) r.sustained = rates[k];
    }
    r.rate_rows = rows.str();
    return r;
  };
  const PathResult old_path = summarise(0);

  std::cout << "profile '" << options.participant_profile << "', 640x480, frame QoS '" << frame_qos << "'\n";
  if (run_clouds) {
    std::cout << "old path: PointCloud2 XYZRGB, " << cloud_bytes << " bytes\n"
              << "  memcpy of those bytes, median: " << cloud_copy.cached_ms << " ms (cache-resident destination), "
              << cloud_copy.uncached_ms << " ms (destination not in cache)\n"
              << "  one-way latency (10 Hz, " << old_path.received << "/" << old_path.sent << " received): median "
              << old_path.median << " ms, p99 " << old_path.p99
              << " ms; median / memcpy: " << old_path.median / cloud_copy.cached_ms << " (cached), "
              << old_path.median / cloud_copy.uncached_ms << " (not cached)\n"
              << "  sustained without loss: " << old_path.sustained << " Hz\n"
              << "  in-process CDR serialize median " << percentile(serialize_ms, 0.5) << " ms, deserialize median "
              << percentile(deserialize_ms, 0.5) << " ms\n"
              << old_path.rate_rows;
  }
  std::ostringstream json_readings;
  if (run_frames) {
    std::cout << "new path: PlainRgbdFrame (depth 16UC1 + rgb8), " << frame_bytes << " bytes of images, "
              << sizeof(proxfusion_msgs::msg::PlainRgbdFrame) << " bytes a sample; lent by the writer: " << frames_lent
              << ", heap fallback: " << frames_heap << "\n"
              << "  memcpy of the image bytes, median: " << frame_copy.cached_ms << " ms (cache-resident), "
              << frame_copy.uncached_ms << " ms (not in cache)\n"
              << "  filling the lent sample (not in the latency), median: " << percentile(fill_ms, 0.5) << " ms\n";
    for (const FrameReading* reading : readings) {
      const PathResult path = summarise(reading->phase_base);
      std::cout << "  read '" << reading->name << "': one-way latency (10 Hz, " << path.received << "/" << path.sent
                << " received): median " << path.median << " ms, p99 " << path.p99
                << " ms; median / memcpy: " << path.median / frame_copy.cached_ms << " (cached), "
                << path.median / frame_copy.uncached_ms << " (not cached)";
      if (run_clouds) std::cout << "; / old path: " << path.median / old_path.median;
      std::cout << "\n    sustained without loss: " << path.sustained << " Hz; samples reused by the writer before "
                << "the reader was done: " << path.torn << "\n"
                << path.rate_rows;
      json_readings << ", \"" << reading->name << "_latency_median_ms\": " << path.median << ", \"" << reading->name
                    << "_latency_p99_ms\": " << path.p99 << ", \"" << reading->name
                    << "_over_memcpy\": " << path.median / frame_copy.cached_ms << ", \"" << reading->name
                    << "_sustained_hz_without_loss\": " << path.sustained << ", \"" << reading->name
                    << "_torn\": " << path.torn;
    }
  }
  if (!json_path.empty()) {
    std::ofstream json(json_path);
    json << "{\"profile\": \"" << options.participant_profile << "\", \"cloud_bytes\": " << cloud_bytes
         << ", \"cloud_memcpy_median_ms\": " << cloud_copy.cached_ms
         << ", \"cloud_memcpy_uncached_median_ms\": " << cloud_copy.uncached_ms
         << ", \"cloud_latency_median_ms\": " << old_path.median << ", \"cloud_latency_p99_ms\": " << old_path.p99
         << ", \"cloud_sustained_hz_without_loss\": " << old_path.sustained << ", \"frame_bytes\": " << frame_bytes
         << ", \"frame_memcpy_median_ms\": " << frame_copy.cached_ms
         << ", \"frame_memcpy_uncached_median_ms\": " << frame_copy.uncached_ms << json_readings.str()
         << ", \"frames_lent\": " << frames_lent << ", \"frames_heap\": " << frames_heap << "}\n";
  }
  std::remove(out_path.c_str());
  std::remove((out_path + ".ready").c_str());
  return 0;
}
