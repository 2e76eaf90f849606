// proxfusion health SERVICE [--instance NAME] [--timeout SECONDS] [--max-age SECONDS] [DDS options]
// Exit 0 when the service's latest heartbeat says OK or WARN, 1 when it says ERROR or none
// arrives in time; prints the heartbeat's health, message and counters. Container health checks
// use it with --max-age: the heartbeat topic is latched, so a service whose executor is wedged
// still hands a new reader its last heartbeat; --max-age accepts only one stamped (host wall
// clock) at most that many seconds ago, i.e. one its timer sent recently.
#include <dirent.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <optional>
#include <vector>

#include "cli.h"
#include "proxfusion/common/time.h"
#include "proxfusion/transport/qos.h"
#include "proxfusion/transport/service_main.h"

namespace proxfusion::cli {

namespace {

const char* kHealthNames[] = {"STARTING", "OK", "WARN", "ERROR", "STOPPING"};

bool healthy(uint8_t health) {
  return health == proxfusion_msgs::msg::ServiceDiagnostics_Constants::OK ||
         health == proxfusion_msgs::msg::ServiceDiagnostics_Constants::WARN;
}

StampNs stamp_of(const proxfusion_msgs::msg::ServiceDiagnostics& d) {
  return static_cast<StampNs>(d.header().stamp().sec()) * 1000000000 +
         static_cast<StampNs>(d.header().stamp().nanosec());
}

// One file per instance in the monitor's folder: "service@instance" (the '/' of the instance
// name replaced), one line "<health> <stamp ns> <pid> <message>".
std::string health_file(const std::string& dir, const std::string& instance_name) {
  std::string name = instance_name;
  for (char& c : name) {
    if (c == '/') c = '@';
  }
  return dir + "/" + name;
}

// The check against the monitor's files: no DDS participant per check. Containers check every
// few seconds, and a participant created and destroyed that often wears out Fast DDS 2.9's
// shared-memory ports (see common/src/dds_node.cpp): a check would then not hear the service.
int health_from_dir(const std::string& dir, const std::string& service, const std::string& instance, double max_age_s) {
  std::vector<std::string> files;
  if (!instance.empty()) {
    files.push_back(health_file(dir, service + "/" + instance));
  } else if (DIR* d = opendir(dir.c_str())) {
    while (const dirent* entry = readdir(d)) {
      const std::string name = entry->d_name;
      if (name.rfind(service + "@", 0) == 0 && name.find(".tmp") == std::string::npos)
        files.push_back(dir + "/" + name);
    }
    closedir(d);
  }
  bool any = false;
  for (const std::string& file : files) {
    std::ifstream in(file);
    int health = -1;
    StampNs stamp = 0;
    long pid = 0;
    std::string message;
    if (!(in >> health >> stamp >> pid)) continue;
    std::getline(in, message);
    any = true;
    const double age = to_seconds(wall_now_ns() - stamp);
    std::cout << file.substr(dir.size() + 1) << ": " << (health >= 0 && health < 5 ? kHealthNames[health] : "?")
              << message << " (pid " << pid << ", heartbeat " << age << " s ago, heard by the monitor)\n";
    if ((max_age_s <= 0 || age <= max_age_s) && healthy(static_cast<uint8_t>(health))) return 0;
  }
  if (!any) std::cout << service << ": the monitor in " << dir << " has heard no heartbeat\n";
  return 1;
}

constexpr const char* kUsage =
    "usage: proxfusion health SERVICE [--instance NAME] [--timeout SECONDS] [--max-age SECONDS] [--dir DIR]\n"
    "                         [--domain N] [--profile NAME] [--profiles FILE]\n"
    "  the service's latest heartbeat; exit 0 when it says OK or WARN, 1 when ERROR, stale (older than\n"
    "  --max-age) or none in time; --dir (or PROXFUSION_HEALTH_DIR) reads a health monitor's files\n";

}  // namespace

// proxfusion-probe monitor --dir DIR [DDS options]: one long-lived participant that hears every
// heartbeat and keeps DIR/<service>@<instance> up to date; `health --dir DIR` (or with
// PROXFUSION_HEALTH_DIR set) reads those files instead of joining the domain itself.
int run_health_monitor(Args args) {
  const std::string dir = take_option(args, "--dir", "");
  DdsOptions options = take_dds_options(args, "proxfusion-cli/monitor");
  if (dir.empty() || !args.empty()) {
    std::cerr << "usage: proxfusion-probe monitor --dir DIR [--domain N] [--profile NAME]\n";
    return 2;
  }
  Executor executor;
  Diagnostics diagnostics;
  DdsNode node(options, executor, diagnostics);
  auto sub = node.subscribe<proxfusion_msgs::msg::ServiceDiagnostics>(
      kDiagnosticsTopic, qos::kLatched, [&](const proxfusion_msgs::msg::ServiceDiagnostics& d) {
        const std::string file = health_file(dir, d.instance());
        const std::string tmp = file + ".tmp";
        {
          std::ofstream out(tmp, std::ios::trunc);
          out << static_cast<int>(d.health()) << " " << stamp_of(d) << " " << d.pid() << " "
              << (d.message().empty() ? "" : "- ") << d.message() << "\n";
        }
        std::rename(tmp.c_str(), file.c_str());
      });
  std::cout << "monitor: heartbeats of domain " << options.domain_id << " into " << dir << std::endl;
  executor.spin();
  return 0;
}

int run_health(Args args) {
  const std::string instance = take_option(args, "--instance", "");
  const std::string timeout_text = take_option(args, "--timeout", "5");
  const std::chrono::milliseconds timeout = to_duration("--timeout", timeout_text);
  const double max_age_s = to_number("--max-age", take_option(args, "--max-age", "0"), 0.0, 86400.0);
  const char* dir_env = std::getenv("PROXFUSION_HEALTH_DIR");
  const std::string dir = take_option(args, "--dir", dir_env ? dir_env : "");
  if (!dir.empty() && args.size() == 1) {
    if (DIR* d = opendir(dir.c_str())) {
      closedir(d);
      return health_from_dir(dir, args[0], instance, max_age_s);
    }
  }
  DdsOptions options = take_dds_options(args, "proxfusion-cli/health");
  expect_positional(args, 1, "SERVICE");
  const std::string service = args[0];
  Executor executor;
  Diagnostics diagnostics;
  DdsNode node(options, executor, diagnostics);
  std::optional<proxfusion_msgs::msg::ServiceDiagnostics> found;
  bool stale_seen = false;
  auto sub = node.subscribe<proxfusion_msgs::msg::ServiceDiagnostics>(
      kDiagnosticsTopic, qos::kLatched, [&](const proxfusion_msgs::msg::ServiceDiagnostics& d) {
        if (d.service() != service) return;
        if (!instance.empty() && d.instance() != service + "/" + instance) return;
        if (max_age_s > 0) {
          if (to_seconds(wall_now_ns() - stamp_of(d)) > max_age_s) {
            stale_seen = true;
            return;
          }
        }
        found = d;
      });
  executor.spin_until([&] { return found.has_value(); }, timeout);
  if (!found) {
    std::cout << service << ": no " << (stale_seen ? "fresh " : "") << "heartbeat on domain " << options.domain_id
              << " within " << timeout_text << " s" << (stale_seen ? " (only stale ones: the service is wedged)" : "")
              << "\n";
    return 1;
  }
  const uint8_t health = found->health();
  std::cout << found->instance() << ": " << (health < 5 ? kHealthNames[health] : "?")
            << (found->message().empty() ? "" : " - ") << found->message() << " (pid " << found->pid() << ", up "
            << static_cast<int>(found->uptime()) << " s)\n";
  for (const auto& c : found->counters()) std::cout << "  " << c.name() << ": " << c.value() << "\n";
  return healthy(health) ? 0 : 1;
}

const Command kHealthCommand = {"health", "check a service's heartbeat (exit 0 when OK or WARN)", kUsage, run_health};

}  // namespace proxfusion::cli
