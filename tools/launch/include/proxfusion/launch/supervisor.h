#pragma once
// Runs a LaunchSystem: starts every service in order, restarts those that fail (per their
// policy, with doubling back-off), and stops everything when asked or when a service marked
// exit_ends_system exits.
#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "launch.pb.h"
#include "proxfusion/launch/process.h"

namespace proxfusion::launch {

struct SupervisorOptions {
  std::string system_dir;                          ///< folder of the system file (configs are relative to it)
  std::vector<std::string> bin_dirs;               ///< where bare executable names are looked up first
  std::string log_dir;                             ///< overrides the system file's log_dir when set
  int domain_id = -1;                              ///< overrides the system file's domain_id when >= 0
  std::vector<std::string> extra_env;              ///< KEY=VALUE for every service
  std::function<void(const std::string&)> report;  ///< status lines ("started perception (pid 12)")
};

class Supervisor {
 public:
  /// Throws std::invalid_argument for duplicate names, unknown `after` names or missing programs.
  Supervisor(pb::LaunchSystem system, SupervisorOptions options);
  ~Supervisor();

  /// Starts everything and supervises until stop() is called or an exit_ends_system service
  /// exits. Returns that service's exit code (0 after stop()).
  int run();
  /// Callable from any thread (a signal thread).
  void stop() { stop_requested_.store(true); }

  /// Restarts so far, by service name (for tests).
  int restarts(const std::string& name) const;

 private:
  struct Entry;
  void start(Entry& entry);
  void stop_all();

  pb::LaunchSystem system_;
  SupervisorOptions options_;
  std::vector<std::unique_ptr<Entry>> entries_;
  std::atomic<bool> stop_requested_{false};
};

}  // namespace proxfusion::launch
