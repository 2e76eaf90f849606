// End to end on DDS: an RGB-D frame as the simulator publishes it (rt/sim/camera/rgbd) through the
// real camera_capture and perception processes to rt/perception/objects, at a fixed rate, with
// perception reading either the plain frame (camera_input FRAMES, data-sharing) or the
// PointCloud2 (POINTS, the old path). Latency is from the frame's stamp (CLOCK_MONOTONIC, set
// just before publish) to the objects' arrival here; frames dropped is what was sent and never
// came out as objects.
//
//   frame_to_objects_bench [--frames 300] [--rate 30] [--inputs points,frames] [--replicas 1]
//                          [--recognition background,inline]
//
// --recognition: perception's recognition in the background (the shipped config) and/or inside
// the frame (recognition.in_background false), each a run of its own; "labelled" is how many of
// the four cubes the last objects message carried a label for.
//
// --callgrind 1: camera_capture and perception run under valgrind's callgrind (its counting
// switched on after the warm-up, by callgrind_control), and what is printed is the instructions
// each executed per frame (Ir, every thread: perception's background recognition included),
// which stay the same from run to run where CPU times do not. Valgrind runs them ~50x slower:
// give a low --rate (2) and few --frames (40). Needs valgrind (apt-get install valgrind).
// --replicas N > 1: N perception processes in SHARED_STREAM mode sharing the frames (each frame's
// objects from one of them); counters and CPU are summed over the replicas, and a frame whose
// objects came more than once is counted as duplicated.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <sstream>
#include <thread>

#include "proxfusion/common/time.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/testing/test_system.h"
#include "proxfusion/topics.h"
#include "proxfusion/transport/qos.h"
#include "support/synthetic_scene.h"

namespace pf = proxfusion;
using namespace std::chrono_literals;

namespace {

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1, static_cast<size_t>(p * (values.size() - 1) + 0.5))];
}

// Four cubes on a table, rendered once: the frame every publish repeats (with a new stamp).
proxfusion_msgs::msg::RgbdFrame scene_frame(pf::Isometry3* X_WorldCamera) {
  pf::perception::testing::SyntheticScene scene = pf::perception::testing::tabletop_scene(3);
  pf::perception::testing::add_cubes(&scene, 4, 3);
  const pf::perception::Cloud cloud = pf::perception::testing::render(scene).cloud;
  *X_WorldCamera = scene.X_WorldCamera;
  proxfusion_msgs::msg::RgbdFrame frame;
  const uint32_t w = cloud.width, h = cloud.height;
  auto& color = frame.color();
  auto& depth = frame.depth();
  color.width(w);
  color.height(h);
  color.encoding("rgb8");
  color.step(3 * w);
  color.data().resize(static_cast<size_t>(3) * w * h);
  depth.width(w);
  depth.height(h);
  depth.encoding("16UC1");
  depth.step(2 * w);
  depth.data().resize(static_cast<size_t>(2) * w * h);
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    const auto& p = cloud.points[i];
    const uint16_t mm = std::isfinite(p.z) ? static_cast<uint16_t>(std::lround(p.z * 1000.0f)) : 0;
    std::memcpy(&depth.data()[2 * i], &mm, 2);
    color.data()[3 * i] = static_cast<uint8_t>(p.rgb >> 16);
    color.data()[3 * i + 1] = static_cast<uint8_t>(p.rgb >> 8);
    color.data()[3 * i + 2] = static_cast<uint8_t>(p.rgb);
  }
  auto& info = frame.camera_info();
  info.width(w);
  info.height(h);
  info.distortion_model("plumb_bob");
  info.d(std::vector<double>(5, 0.0));
  info.k({scene.camera.fx, 0, scene.camera.cx, 0, scene.camera.fy, scene.camera.cy, 0, 0, 1});
  return frame;
}

// CPU seconds (user + system) a process has used so far, from /proc/<pid>/stat.
double cpu_seconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t end_of_name = text.rfind(')');
  if (end_of_name == std::string::npos) return 0;
  std::istringstream fields(text.substr(end_of_name + 2));
  std::string field;
  double utime = 0, stime = 0;
  for (int i = 3; i <= 15 && fields >> field; ++i) {  // fields 14 and 15: utime, stime (clock ticks)
    if (i == 14) utime = std::stod(field);
    if (i == 15) stime = std::stod(field);
  }
  return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// The instructions (Ir) a callgrind output file counts, from its "summary:" or "totals:" line; -1
// when there is none.
double callgrind_instructions(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  double total = -1;
  while (std::getline(in, line)) {
    for (const char* key : {"summary: ", "totals: "}) {
      if (line.rfind(key, 0) == 0) total = std::stod(line.substr(std::strlen(key)));
    }
  }
  return total;
}

struct Result {
  std::vector<double> latency_ms;
  int sent = 0;
  size_t labelled_in_last = 0, objects_in_last = 0;
  uint64_t perception_dropped = 0, processed = 0, duplicated = 0;
  double camera_capture_cpu_ms = 0, perception_cpu_ms = 0;                // per frame
  double camera_capture_instructions = -1, perception_instructions = -1;  // per frame, --callgrind
};

Result run(const std::string& input, int frames, double rate, int replicas, bool in_background, bool callgrind) {
  pf::testing::TestSystem system("frame_to_objects_" + input);
  // Under callgrind: valgrind runs the service, counting nothing until switched on.
  std::map<std::string, std::string> callgrind_out;  // by process name
  const auto start_service = [&](const std::string& name, const std::string& service, const std::string& config,
                                 const std::string& overrides) {
    std::vector<std::string> wrapper;
    if (callgrind) {
      callgrind_out[name] = system.log_dir() + "/" + name + ".callgrind";
      wrapper = {"/usr/bin/valgrind", "--tool=callgrind", "--instr-atstart=no",
                 "--callgrind-out-file=" + callgrind_out[name]};
    }
    system.start_service(name, service, config, overrides, wrapper);
  };
  start_service("camera_capture", "camera_capture", "camera_capture.textproto", "");
  std::vector<std::string> perceptions;
  for (int r = 0; r < replicas; ++r) {
    perceptions.push_back(r == 0 ? "perception" : "perception_" + std::to_string(r + 1));
    start_service(perceptions.back(), "perception", "perception.textproto",
                  std::string("model_library: \"") + PERCEPTION_MODELS_FILE + "\"\nservice { heartbeat_period_s: 0.5" +
                      (replicas > 1 ? " replication { mode: SHARED_STREAM }" : "") + " }\ncamera_input: " + input +
                      "\nrecognition { in_background: " + (in_background ? "true" : "false") + " }\n");
  }
  auto& node = system.node();
  pf::Isometry3 X_WorldCamera;
  proxfusion_msgs::msg::RgbdFrame frame = scene_frame(&X_WorldCamera);
  auto extrinsics = node.advertise<geometry_msgs::msg::TransformStamped>("rt/artag/extrinsics", pf::qos::kLatched);
  extrinsics.publish(pf::msgs::to_transform_stamped(X_WorldCamera, 1, "base", "camera_color_optical_frame"));
  auto sim = node.advertise<proxfusion_msgs::msg::RgbdFrame>("rt/sim/camera/rgbd", pf::qos::kSensorLarge);
  Result result;
  std::map<std::string, std::map<std::string, uint64_t>> counters_of;  // by instance (one per replica)
  auto diagnostics = node.subscribe<proxfusion_msgs::msg::ServiceDiagnostics>(
      pf::topics::kDiagnostics, pf::qos::kLatched, [&](const proxfusion_msgs::msg::ServiceDiagnostics& d) {
        if (d.service() != "perception") return;
        for (const auto& c : d.counters()) counters_of[d.instance()][c.name()] = c.value();
      });
  const auto counter = [&](const std::string& name) {
    uint64_t sum = 0;
    for (auto& [instance, counters] : counters_of) sum += counters[name];
    return sum;
  };
  std::map<pf::StampNs, int> objects_per_stamp;
  bool warm = false;
  auto objects = node.subscribe<proxfusion_msgs::msg::DetectedObjectArray>(
      "rt/perception/objects", pf::qos::kState,
      [&](const proxfusion_msgs::msg::DetectedObjectArray& m) {
        if (!warm) return;
        result.objects_in_last = m.objects().size();
        result.labelled_in_last = static_cast<size_t>(std::count_if(
            m.objects().begin(), m.objects().end(), [](const auto& o) { return o.label() != "unknown"; }));
        if (++objects_per_stamp[pf::msgs::to_stamp(m.header().stamp())] > 1) {
          ++result.duplicated;
          return;
        }
        result.latency_ms.push_back(pf::to_seconds(pf::steady_now_ns() - pf::msgs::to_stamp(m.header().stamp())) * 1e3);
      },
      pf::SubscribeOptions{256});
  // Warm-up: until objects come out (discovery, the first recognitions).
  const auto period = std::chrono::nanoseconds(static_cast<int64_t>(1e9 / rate));
  bool any = false;
  auto probe = node.subscribe<proxfusion_msgs::msg::DetectedObjectArray>("rt/perception/objects", pf::qos::kState,
                                                                         [&](const auto&) { any = true; });
  for (int i = 0; i < (callgrind ? 3000 : 600) && !any; ++i) {
    frame.header(pf::msgs::make_header(pf::steady_now_ns(), "camera_color_optical_frame"));
    sim.publish(frame);
    system.wait_for([] { return false; }, std::chrono::duration_cast<std::chrono::milliseconds>(period));
  }
  if (!any) {
    std::cerr << input << ": no objects within the warm-up\n" << system.logs();
    return result;
  }
  // Replicas: long enough for each to hear the others (membership) before measuring.
  system.wait_for([] { return false; }, replicas > 1 ? 4s : 1s);
  const std::string dropped_key = input == "FRAMES" ? "dropped/rt/camera/frame" : "dropped/rt/camera/points";
  const uint64_t dropped_before = counter(dropped_key), processed_before = counter("frames/processed");
  warm = true;
  const pid_t capture_pid = system.process("camera_capture").pid();
  const double capture_cpu = cpu_seconds(capture_pid);
  const auto perception_cpu_now = [&] {
    double sum = 0;
    for (const std::string& name : perceptions) sum += cpu_seconds(system.process(name).pid());
    return sum;
  };
  const double perception_cpu = perception_cpu_now();
  const auto callgrind_control = [&](const std::string& option) {
    for (const auto& [name, out] : callgrind_out) {
      const std::string command =
          "callgrind_control " + option + " " + std::to_string(system.process(name).pid()) + " > /dev/null";
      if (std::system(command.c_str()) != 0) std::cerr << "callgrind_control " << option << " " << name << " failed\n";
    }
  };
  if (callgrind) callgrind_control("--instr=on");
  // Between frames the executor runs (objects are stamped on arrival in its callback).
  auto next = std::chrono::steady_clock::now();
  for (int i = 0; i < frames; ++i) {
    const auto wait = next - std::chrono::steady_clock::now();
    if (wait > 0ms) {
      node.executor().spin_until([] { return false; }, std::chrono::duration_cast<std::chrono::milliseconds>(wait));
    }
    next += period;
    frame.sequence_number(static_cast<uint32_t>(i));
    frame.header(pf::msgs::make_header(pf::steady_now_ns(), "camera_color_optical_frame"));
    sim.publish(frame);
    ++result.sent;
  }
  system.wait_for([] { return false; }, callgrind ? 5s : 2s);  // heartbeats with the last counters
  // (the 2 s idle add a little: heartbeats only)
  result.camera_capture_cpu_ms = (cpu_seconds(capture_pid) - capture_cpu) * 1e3 / result.sent;
  result.perception_cpu_ms = (perception_cpu_now() - perception_cpu) * 1e3 / result.sent;
  result.perception_dropped = counter(dropped_key) - dropped_before;
  result.processed = counter("frames/processed") - processed_before;
  if (callgrind) {
    callgrind_control("--instr=off");  // the counts so far are written when the process exits
    for (const auto& [name, out] : callgrind_out) system.stop(name, 60s);
    const double capture = callgrind_instructions(callgrind_out["camera_capture"]);
    const double perception = callgrind_instructions(callgrind_out["perception"]);
    if (capture >= 0) result.camera_capture_instructions = capture / result.sent;
    if (perception >= 0 && result.processed > 0) result.perception_instructions = perception / result.processed;
  }
  return result;
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 300;
  double rate = 30;
  std::string inputs = "points,frames";
  int replicas = 1;
  std::string recognition = "background,inline";
  bool callgrind = false;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    if (key == "--frames") frames = std::stoi(argv[i + 1]);
    if (key == "--rate") rate = std::stod(argv[i + 1]);
    if (key == "--inputs") inputs = argv[i + 1];
    if (key == "--replicas") replicas = std::max(1, std::stoi(argv[i + 1]));
    if (key == "--recognition") recognition = argv[i + 1];
    if (key == "--callgrind") callgrind = std::string(argv[i + 1]) != "0";
  }
  std::cout << "frame -> objects through camera_capture and perception, " << frames << " frames at " << rate
            << " Hz, profile loopback, " << replicas << " perception replica(s)\n";
  for (const std::string input : {"POINTS", "FRAMES"}) {
    std::string lower = input;
    std::transform(lower.begin(), lower.end(), lower.begin(), ::tolower);
    if (inputs.find(lower) == std::string::npos) continue;
    for (const bool in_background : {true, false}) {
      if (recognition.find(in_background ? "background" : "inline") == std::string::npos) continue;
      const Result r = run(input, frames, rate, replicas, in_background, callgrind);
      std::cout << "  camera_input " << input << ", recognition " << (in_background ? "in the background" : "inline")
                << ": objects for " << r.latency_ms.size() << " of " << r.sent << " frames (perception processed "
                << r.processed << ", dropped " << r.perception_dropped << " in its mailbox, " << r.duplicated
                << " duplicated); latency p50 " << percentile(r.latency_ms, 0.5) << " ms, p99 "
                << percentile(r.latency_ms, 0.99) << " ms, max " << percentile(r.latency_ms, 1.0)
                << " ms; CPU per frame: camera_capture " << r.camera_capture_cpu_ms << " ms, perception "
                << r.perception_cpu_ms << " ms; labelled " << r.labelled_in_last << " of " << r.objects_in_last << "\n";
      if (callgrind) {
        std::cout << "    instructions per frame (callgrind Ir, all threads): camera_capture "
                  << r.camera_capture_instructions / 1e6 << " M (per frame sent), perception "
                  << r.perception_instructions / 1e6 << " M (per frame processed)\n";
      }
    }
  }
  return 0;
}
