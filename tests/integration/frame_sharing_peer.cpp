// frame_sharing_peer: one end of the plain-frame path, for frame_sharing_restart_test.
//   frame_sharing_peer --role write --name w1 --status FILE --domain N --profile P [--rate 30]
//   frame_sharing_peer --role read  --status FILE --domain N --profile P [--hold-ms 0] [--mailbox 4]
// The writer publishes 640x480 PlainRgbdFrames on rt/test/frame (qos frames) at --rate, each
// filled in a sample lent by the writer, frame_id = its name, sequence numbers from 1. The
// reader reads each frame in place (subscribe_in_place: in the writer's pool, with data-sharing)
// and checks it (sequence and name in the frame, the depth pattern that follows from the
// sequence); then it holds the frame --hold-ms, as a slow service would, and asks the sample's
// check whether the writer has reused it meanwhile ("torn"; otherwise a bad pattern is
// "corrupt"). Both rewrite their status file (key value lines) every 100 ms until SIGTERM or
// SIGKILL; the writer's says how long its participant and writer took to make (startup_s) and
// when it matched its first reader (first_matched_s, from then), the reader's when the first
// frame of each writer came (first_from_<name>_s, from its start).
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <thread>

#include "proxfusion/common/time.h"
#include "proxfusion/msgs/plain_frame.h"
#include "proxfusion/transport/dds_node.h"
#include "proxfusion/transport/qos.h"

namespace pf = proxfusion;
using namespace std::chrono_literals;

namespace {

std::atomic<bool> g_stop{false};

void write_status(const std::string& path, const std::map<std::string, double>& values) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary);
    for (const auto& [key, value] : values) out << key << " " << value << "\n";
  }
  std::rename(temporary.c_str(), path.c_str());  // readers never see half a file
}

// The depth pattern of frame `sequence` at pixel i (checked by the reader).
uint16_t depth_at(uint32_t sequence, size_t i) { return static_cast<uint16_t>((sequence * 7 + i) & 0xffff); }

}  // namespace

int main(int argc, char** argv) {
  const auto process_start = std::chrono::steady_clock::now();
  std::map<std::string, std::string> args;
  for (int i = 1; i + 1 < argc; i += 2) args[argv[i]] = argv[i + 1];
  auto arg = [&](const std::string& key, const std::string& fallback) {
    auto it = args.find(key);
    return it == args.end() ? fallback : it->second;
  };
  const std::string role = arg("--role", "");
  const std::string status = arg("--status", "");
  if ((role != "write" && role != "read") || status.empty()) {
    std::cerr << "usage: frame_sharing_peer --role write|read --status FILE [--name N] [--domain D] [--profile P] "
                 "[--rate HZ]\n";
    return 2;
  }
  std::signal(SIGTERM, [](int) { g_stop = true; });
  pf::DdsOptions options;
  options.profiles_file = arg("--profiles", "");
  options.participant_profile = arg("--profile", "loopback");
  options.domain_id = static_cast<uint32_t>(std::stoul(arg("--domain", "0")));
  options.participant_name = "frame_sharing_peer/" + role;
  options.log_peers = false;
  pf::Executor executor;
  pf::Diagnostics diagnostics;
  pf::DdsNode node(options, executor, diagnostics);
  const char* topic = "rt/test/frame";

  if (role == "write") {
    const std::string name = arg("--name", "w");
    const double rate = std::stod(arg("--rate", "30"));
    auto pub = node.advertise<proxfusion_msgs::msg::PlainRgbdFrame>(topic, pf::qos::kFrames);
    const auto started = std::chrono::steady_clock::now();
    std::map<std::string, double> s{{"written", 0},
                                    {"failed", 0},
                                    {"lent", 0},
                                    {"max_publish_ms", 0},
                                    {"startup_s", std::chrono::duration<double>(started - process_start).count()}};
    auto next = started;
    uint32_t sequence = 0;
    auto last_status = started;
    while (!g_stop) {
      std::this_thread::sleep_until(next);
      next += std::chrono::nanoseconds(static_cast<int64_t>(1e9 / rate));
      const pf::StampNs start = pf::steady_now_ns();
      auto frame = pub.loan();
      if (frame.lent()) s["lent"] += 1;
      ++sequence;
      frame->width(640);
      frame->height(480);
      frame->fx(570.3f);
      frame->fy(570.3f);
      frame->cx(319.5f);
      frame->cy(239.5f);
      frame->depth_scale_m(0.001f);
      frame->sequence_number(sequence);
      frame->extrinsics_source(0);
      pf::msgs::set_stamp(*frame, pf::steady_now_ns());  // the same clock in every process of the host
      pf::msgs::set_text(frame->frame_id(), name);
      pf::msgs::set_text(frame->extrinsics_parent_frame(), "");
      for (size_t i = 0; i < frame->depth().size(); ++i) frame->depth()[i] = depth_at(sequence, i);
      const bool ok = pub.publish(std::move(frame));
      s[ok ? "written" : "failed"] += 1;
      s["max_publish_ms"] = std::max(s["max_publish_ms"], pf::to_seconds(pf::steady_now_ns() - start) * 1e3);
      s["matched"] = static_cast<double>(pub.matched_subscribers());
      if (s["matched"] > 0 && !s.count("first_matched_s")) {  // seconds from start to its first reader
        s["first_matched_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      }
      if (std::chrono::steady_clock::now() - last_status > 100ms) {
        s["loans_refused"] = static_cast<double>(diagnostics.value(std::string("loans/refused/") + topic));
        write_status(status, s);
        last_status = std::chrono::steady_clock::now();
      }
    }
    return 0;
  }

  const auto hold = std::chrono::milliseconds(std::stoi(arg("--hold-ms", "0")));
  std::map<std::string, double> s{{"received", 0}, {"corrupt", 0}, {"torn", 0}};
  std::map<std::string, double> from;  // frames per writer name, and when the first came
  const auto started = std::chrono::steady_clock::now();
  auto sub = node.subscribe_in_place<proxfusion_msgs::msg::PlainRgbdFrame>(
      topic, pf::qos::kFrames,
      [&](const proxfusion_msgs::msg::PlainRgbdFrame& frame, const pf::SampleCheck& check) {
        const std::string problem = pf::msgs::validate_plain_frame(frame);
        bool good = problem.empty();
        for (size_t i = 0; good && i < frame.depth().size(); i += 997) {
          good = frame.depth()[i] == depth_at(frame.sequence_number(), i);
        }
        const std::string writer = pf::msgs::text_of(frame.frame_id());
        const uint32_t sequence = frame.sequence_number();
        const pf::StampNs written = pf::msgs::stamp_of(frame);
        if (hold.count() > 0) std::this_thread::sleep_for(hold);
        // The frame's age when checked (since the writer stamped it), for the pool's lifetime:
        // the oldest frame still intact, the youngest already torn.
        const double age_ms = pf::to_seconds(pf::steady_now_ns() - written) * 1e3;
        if (!check.intact()) {
          s["torn"] += 1;
          s["youngest_torn_ms"] = s.count("youngest_torn_ms") ? std::min(s["youngest_torn_ms"], age_ms) : age_ms;
          return;
        }
        if (problem.empty()) s["oldest_intact_ms"] = std::max(s["oldest_intact_ms"], age_ms);
        s[good ? "received" : "corrupt"] += 1;
        if (good) {
          if (!from.count("from_" + writer)) {
            from["first_from_" + writer + "_s"] =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
          }
          from["from_" + writer] += 1;
          s["last_sequence"] = sequence;
        }
      },
      pf::SubscribeOptions{static_cast<size_t>(std::stoul(arg("--mailbox", "4")))});
  while (!g_stop) {
    executor.spin_until([] { return g_stop.load(); }, 100ms);
    std::map<std::string, double> all = s;
    all.insert(from.begin(), from.end());
    all["matched"] = static_cast<double>(sub.matched_publishers());
    write_status(status, all);
  }
  return 0;
}
