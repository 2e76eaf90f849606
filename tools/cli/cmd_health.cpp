// proxfusion health SERVICE [--instance NAME] [--timeout SECONDS] [--max-age SECONDS] [DDS options]
// Exit 0 when the service's latest heartbeat says OK or WARN, 1 when it says ERROR or none
// arrives in time; prints the heartbeat's health, message and counters. Container health checks
// use it with --max-age: the heartbeat topic is latched, so a service whose executor is wedged
// still hands a new reader its last heartbeat; --max-age accepts only one stamped (host wall
// clock) at most that many seconds ago, i.e. one its timer sent recently.
#include <iostream>
#include <optional>

#include "cli.h"
#include "proxfusion/common/time.h"
#include "proxfusion/transport/qos.h"
#include "proxfusion/transport/service_main.h"

namespace proxfusion::cli {

int run_health(Args args) {
  const std::string instance = take_option(args, "--instance", "");
  const double timeout_s = std::stod(take_option(args, "--timeout", "5"));
  const double max_age_s = std::stod(take_option(args, "--max-age", "0"));
  DdsOptions options = take_dds_options(args, "proxfusion-cli/health");
  if (args.size() != 1) {
    std::cerr
        << "usage: proxfusion health SERVICE [--instance NAME] [--timeout SECONDS] [--max-age SECONDS] [--domain N]"
           " [--profile NAME]\n";
    return 2;
  }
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
          const StampNs stamp = static_cast<StampNs>(d.header().stamp().sec()) * 1000000000 +
                                static_cast<StampNs>(d.header().stamp().nanosec());
          if (to_seconds(wall_now_ns() - stamp) > max_age_s) {
            stale_seen = true;
            return;
          }
        }
        found = d;
      });
  executor.spin_until([&] { return found.has_value(); },
                      std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000)));
  if (!found) {
    std::cout << service << ": no " << (stale_seen ? "fresh " : "") << "heartbeat on domain " << options.domain_id
              << " within " << timeout_s << " s" << (stale_seen ? " (only stale ones: the service is wedged)" : "")
              << "\n";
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

}  // namespace proxfusion::cli
