// proxfusion health SERVICE [--instance NAME] [--timeout SECONDS] [DDS options]
// Exit 0 when the service's latest heartbeat says OK or WARN, 1 when it says ERROR or none
// arrives in time; prints the heartbeat's health, message and counters. Container health checks
// use it.
#include <iostream>
#include <optional>

#include "cli.h"
#include "proxfusion/transport/qos.h"
#include "proxfusion/transport/service_main.h"

namespace proxfusion::cli {

namespace {

constexpr const char* kUsage =
    "usage: proxfusion health SERVICE [--instance NAME] [--timeout SECONDS] [--domain N] [--profile NAME]\n"
    "                         [--profiles FILE]\n"
    "  the service's latest heartbeat; exit 0 when it says OK or WARN, 1 when ERROR or none in time\n";

int run_health(Args args) {
  const std::string instance = take_option(args, "--instance", "");
  const std::string timeout_text = take_option(args, "--timeout", "5");
  const std::chrono::milliseconds timeout = to_duration("--timeout", timeout_text);
  DdsOptions options = take_dds_options(args, "proxfusion-cli/health");
  expect_positional(args, 1, "SERVICE");
  const std::string service = args[0];
  Executor executor;
  Diagnostics diagnostics;
  DdsNode node(options, executor, diagnostics);
  std::optional<proxfusion_msgs::msg::ServiceDiagnostics> found;
  auto sub = node.subscribe<proxfusion_msgs::msg::ServiceDiagnostics>(
      kDiagnosticsTopic, qos::kLatched, [&](const proxfusion_msgs::msg::ServiceDiagnostics& d) {
        if (d.service() != service) return;
        if (!instance.empty() && d.instance() != service + "/" + instance) return;
        found = d;
      });
  executor.spin_until([&] { return found.has_value(); }, timeout);
  if (!found) {
    std::cout << service << ": no heartbeat on domain " << options.domain_id << " within " << timeout_text << " s\n";
    return 1;
  }
  static const char* names[] = {"STARTING", "OK", "WARN", "ERROR", "STOPPING"};
  const uint8_t health = found->health();
  std::cout << found->instance() << ": " << (health < 5 ? names[health] : "?")
            << (found->message().empty() ? "" : " - ") << found->message() << " (pid " << found->pid() << ", up "
            << static_cast<int>(found->uptime()) << " s)\n";
  for (const auto& c : found->counters()) std::cout << "  " << c.name() << ": " << c.value() << "\n";
  return health == proxfusion_msgs::msg::ServiceDiagnostics_Constants::OK ||
                 health == proxfusion_msgs::msg::ServiceDiagnostics_Constants::WARN
             ? 0
             : 1;
}

}  // namespace

const Command kHealthCommand = {"health", "check a service's heartbeat (exit 0 when OK or WARN)", kUsage, run_health};

}  // namespace proxfusion::cli
