#pragma once
// A child process with its own log file, in its own process group, that dies with its parent
// (PR_SET_PDEATHSIG), so neither a crashed launcher nor a failed test leaves services behind.
#include <sys/types.h>

#include <chrono>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace proxfusion::launch {

struct ProcessSpec {
  std::string name;               ///< for messages
  std::string executable;         ///< absolute path, or a name looked up in PATH
  std::vector<std::string> args;  ///< without argv[0]
  std::vector<std::string> env;   ///< KEY=VALUE added to (or replacing in) this process's environment
  std::string log_path;           ///< stdout and stderr are appended here; empty: inherit both
  bool console = false;           ///< stdout stays on this process's stdout (stderr still logged)
};

class SpawnError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Process {
 public:
  /// Starts the process. Throws SpawnError when it cannot be started (e.g. no such executable).
  static std::unique_ptr<Process> spawn(const ProcessSpec& spec);
  ~Process();  ///< terminates it if still running (SIGTERM, then SIGKILL after 2 s)
  // One object per child: a copy's destructor would terminate the child the original still runs.
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  pid_t pid() const { return pid_; }
  const ProcessSpec& spec() const { return spec_; }
  /// Reaps without blocking; true while it runs.
  bool running();
  /// Exit code, or 128 + signal number when killed; nothing while running.
  std::optional<int> exit_code();
  /// Waits up to `timeout` for the process to exit.
  bool wait_for_exit(std::chrono::milliseconds timeout);
  /// Sends `sig` to the process group.
  void send_signal(int sig);
  /// SIGTERM, wait up to `grace`, then SIGKILL. Returns the exit code.
  int terminate(std::chrono::milliseconds grace);

 private:
  Process(ProcessSpec spec, pid_t pid) : spec_(std::move(spec)), pid_(pid) {}
  ProcessSpec spec_;
  pid_t pid_;
  std::optional<int> exit_code_;
};

/// Looks up a bare program name in the given folders, then in PATH; returns it unchanged if it
/// contains a '/'. Empty when not found.
std::string find_executable(const std::string& name, const std::vector<std::string>& folders);

}  // namespace proxfusion::launch
