#pragma once
// Integration-test harness: runs real service executables as processes on a DDS domain of the
// test's own, over loopback only, and gives the test a DDS node of its own on that domain.
//
//   TestSystem system("camera_chain");                 // domain reserved, logs in build/test-logs/
//   system.start("robot_sim", {"--config", system.config("robot_sim.textproto", overrides)});
//   auto sub = system.node().subscribe<...>(...);
//   ASSERT_TRUE(system.wait_for([&] { return got_extrinsics; }, 20s)) << system.logs();
//
// Waits are on conditions with timeouts, never fixed sleeps. Every process is torn down in the
// destructor (and dies with the test process if that crashes, see launch::Process).
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "proxfusion/launch/process.h"
#include "proxfusion/transport/dds_node.h"

namespace proxfusion::testing {

class TestSystem {
 public:
  /// Reserves a free domain id (a lock file per id) and creates the log folder
  /// <build>/test-logs/<name>-<pid>/.
  explicit TestSystem(const std::string& name);
  ~TestSystem();
  TestSystem(const TestSystem&) = delete;
  TestSystem& operator=(const TestSystem&) = delete;

  uint32_t domain_id() const { return domain_id_; }
  /// The environment every child gets: domain, loopback profile, profiles file.
  std::vector<std::string> environment() const;

  /// Starts `executable` (a name in the build's bin folder, or a path) under `name`.
  launch::Process& start(const std::string& name, const std::string& executable, const std::vector<std::string>& args);
  /// Starts a service with the shipped deploy/config/<shipped_config> and, when not empty, the
  /// text `overrides` merged over it (written to the log folder, passed as --override). With a
  /// `wrapper` (a program and its options, e.g. valgrind's), the service runs under it: the
  /// service's path and arguments follow the wrapper's.
  launch::Process& start_service(const std::string& name, const std::string& executable,
                                 const std::string& shipped_config, const std::string& overrides = "",
                                 const std::vector<std::string>& wrapper = {});
  /// Everything an experiment runs on but the coordinator, with their shipped configs: robot_sim,
  /// camera_capture, artag_extrinsics, perception, finger_sensing, calibration (its state in the
  /// log folder) and exploration.
  void start_experiment_services();
  launch::Process& process(const std::string& name);
  /// Stops one process (SIGTERM, then SIGKILL after `grace`); returns its exit code.
  int stop(const std::string& name, std::chrono::milliseconds grace = std::chrono::seconds(5));

  /// The test's own DDS node (created on first use) and its executor.
  DdsNode& node();
  Executor& executor() { return executor_; }
  Diagnostics& diagnostics() { return diagnostics_; }

  /// Spins the test node's executor until `done()` or the timeout (times
  /// PROXFUSION_TIME_BUDGET_SCALE). Fails fast (returns false) if a started process has exited,
  /// unless `allow_exits`.
  bool wait_for(const std::function<bool()>& done, std::chrono::milliseconds timeout, bool allow_exits = false);

  /// Writes a file into the log folder and returns its path.
  std::string write_file(const std::string& name, const std::string& content) const;
  const std::string& log_dir() const { return log_dir_; }
  /// The last `lines` lines of every process log, for failure messages.
  std::string logs(size_t lines = 40) const;

 private:
  std::string name_;
  uint32_t domain_id_ = 0;
  int lock_fd_ = -1;
  std::string log_dir_;
  Executor executor_;
  Diagnostics diagnostics_;
  std::unique_ptr<DdsNode> node_;
  std::map<std::string, std::unique_ptr<launch::Process>> processes_;
  std::vector<std::string> order_;
};

/// Source tree, build bin folder and shared data folder (from the build).
std::string source_dir();
std::string bin_dir();
std::string shared_data_dir();

}  // namespace proxfusion::testing
