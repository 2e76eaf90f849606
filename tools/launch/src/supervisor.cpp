#include "proxfusion/launch/supervisor.h"

#include "proxfusion/common/filesystem.h"
#include "proxfusion/common/shm_cleanup.h"

#include <signal.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>
#include <thread>

namespace proxfusion::launch {

using Clock = std::chrono::steady_clock;

struct Supervisor::Entry {
  pb::LaunchService spec;
  ProcessSpec process_spec;
  std::unique_ptr<Process> process;
  int restarts = 0;
  int consecutive_failures = 0;
  bool finished = false;  // exited and will not be restarted
  Clock::time_point started_at{};
  Clock::time_point restart_at{};
};

namespace {

std::string join_path(const std::string& dir, const std::string& path) {
  if (path.empty() || path[0] == '/' || dir.empty()) return path;
  return dir + "/" + path;
}

std::string now_text() {
  const std::time_t t = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&t, &utc);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

}  // namespace

Supervisor::Supervisor(pb::LaunchSystem system, SupervisorOptions options)
    : system_(std::move(system)), options_(std::move(options)) {
  if (!options_.report) options_.report = [](const std::string&) {};
  const std::string log_dir = options_.log_dir.empty() ? system_.log_dir() : options_.log_dir;
  make_dirs(log_dir);
  const int domain = options_.domain_id >= 0 ? options_.domain_id : static_cast<int>(system_.domain_id());
  std::set<std::string> names;
  for (const pb::LaunchService& service : system_.service()) {
    if (!names.insert(service.name()).second)
      throw std::invalid_argument("service '" + service.name() + "' is listed twice");
    for (const std::string& after : service.after()) {
      if (!names.count(after)) {
        throw std::invalid_argument("service '" + service.name() + "' starts after '" + after +
                                    "', which is not listed before it");
      }
    }
    auto entry = std::make_unique<Entry>();
    entry->spec = service;
    ProcessSpec& ps = entry->process_spec;
    ps.name = service.name();
    ps.executable = find_executable(service.executable(), options_.bin_dirs);
    if (ps.executable.empty())
      throw std::invalid_argument("service '" + service.name() + "': no program '" + service.executable() + "'");
    if (service.has_config()) {
      ps.args = {"--config", join_path(options_.system_dir, service.config())};
    }
    ps.args.insert(ps.args.end(), service.args().begin(), service.args().end());
    ps.env = {"PROXFUSION_DOMAIN_ID=" + std::to_string(domain),
              "PROXFUSION_DDS_PARTICIPANT_PROFILE=" + system_.participant_profile()};
    ps.env.insert(ps.env.end(), options_.extra_env.begin(), options_.extra_env.end());
    ps.env.insert(ps.env.end(), service.env().begin(), service.env().end());
    ps.log_path = log_dir + "/" + service.name() + ".log";
    ps.console = service.console();
    entries_.push_back(std::move(entry));
  }
}

Supervisor::~Supervisor() { stop_all(); }

void Supervisor::start(Entry& entry) {
  {
    std::ofstream log(entry.process_spec.log_path, std::ios::app);
    log << "==== " << now_text() << " proxfusion-launch: starting " << entry.spec.name()
        << (entry.restarts ? " (restart " + std::to_string(entry.restarts) + ")" : std::string()) << "\n";
  }
  entry.process = Process::spawn(entry.process_spec);
  entry.started_at = Clock::now();
  options_.report("started " + entry.spec.name() + " (pid " + std::to_string(entry.process->pid()) + ", log " +
                  entry.process_spec.log_path + ")");
}

int Supervisor::run() {
  for (auto& entry : entries_) start(*entry);
  while (!stop_requested_.load()) {
    const auto now = Clock::now();
    for (auto& entry_ptr : entries_) {
      Entry& entry = *entry_ptr;
      if (entry.finished) continue;
      if (!entry.process) {  // waiting for a restart
        if (now >= entry.restart_at) start(entry);
        continue;
      }
      if (entry.process->running()) {
        // A service that has stayed up for a while is healthy again: its back-off starts over.
        if (now - entry.started_at > std::chrono::seconds(10)) entry.consecutive_failures = 0;
        continue;
      }
      const int code = entry.process->exit_code().value_or(-1);
      options_.report(entry.spec.name() + " exited with code " + std::to_string(code));
      entry.process.reset();
      const bool failed = code != 0;
      if (failed) {
        // A crashed participant leaves its shared-memory segment in /dev/shm (up to 64 MiB):
        // free it now rather than at the next boot. Only segments: the others hold its ports.
        const ShmCleanup freed = clean_dead_fastdds_shm(false);
        if (freed.segments_removed > 0) {
          options_.report("freed " + std::to_string(freed.bytes_freed / (1024 * 1024)) + " MiB of shared memory " +
                          entry.spec.name() + " left");
        }
      }
      const bool final_word = std::find(entry.spec.final_exit_codes().begin(), entry.spec.final_exit_codes().end(),
                                        code) != entry.spec.final_exit_codes().end();
      const bool restart = !final_word && (entry.spec.restart() == pb::LaunchService::ALWAYS ||
                                           (entry.spec.restart() == pb::LaunchService::ON_FAILURE && failed));
      const bool may_restart = restart && entry.restarts < static_cast<int>(entry.spec.max_restarts());
      // A service that ends the system does so when it finishes, or fails for good.
      if (entry.spec.exit_ends_system() && (!failed || !may_restart)) {
        stop_all();
        return code;
      }
      if (!may_restart) {
        if (restart) options_.report(entry.spec.name() + " reached its restart limit; not restarting");
        entry.finished = true;
        continue;
      }
      entry.consecutive_failures = failed ? entry.consecutive_failures + 1 : 0;
      // restart_backoff_s, doubled for every further failure in a row (at most 32 times).
      const double backoff =
          entry.spec.restart_backoff_s() * (1 << std::min(std::max(entry.consecutive_failures - 1, 0), 5));
      entry.restart_at = now + std::chrono::milliseconds(static_cast<int64_t>(backoff * 1000));
      options_.report("restarting " + entry.spec.name() + " in " + std::to_string(backoff) + " s");
      ++entry.restarts;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  stop_all();
  return 0;
}

void Supervisor::stop_all() {
  // Ask everyone at once, then wait: stop time is one timeout, not one per service.
  for (auto it = entries_.rbegin(); it != entries_.rend(); ++it) {
    if ((*it)->process) (*it)->process->send_signal(SIGTERM);
  }
  const auto grace = std::chrono::milliseconds(static_cast<int64_t>(system_.stop_timeout_s() * 1000));
  for (auto it = entries_.rbegin(); it != entries_.rend(); ++it) {
    if ((*it)->process) {
      (*it)->process->terminate(grace);
      (*it)->process.reset();
    }
  }
}

int Supervisor::restarts(const std::string& name) const {
  for (const auto& entry : entries_) {
    if (entry->spec.name() == name) return entry->restarts;
  }
  return -1;
}

}  // namespace proxfusion::launch
