#include "proxfusion/testing/test_system.h"

#include "proxfusion/common/filesystem.h"
#include "proxfusion/common/shm_cleanup.h"
#include "proxfusion/transport/goal_protocol.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <deque>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace proxfusion::testing {

std::string source_dir() { return PROXFUSION_SOURCE_DIR; }
std::string bin_dir() { return PROXFUSION_BIN_DIR; }
std::string shared_data_dir() { return PROXFUSION_SHARED_DATA_DIR; }

namespace {

std::string profiles_file() { return source_dir() + "/deploy/dds/profiles.xml"; }

}  // namespace

TestSystem::TestSystem(const std::string& name) : name_(name) {
  // Domain ids 1..200 (Fast DDS allows up to 232 with the default port mapping). The lock is
  // held for the life of the test, so parallel tests never share a domain.
  for (uint32_t offset = 0; offset < 200; ++offset) {
    const uint32_t domain = 1 + (static_cast<uint32_t>(getpid()) + offset) % 200;
    const std::string lock_path = "/tmp/proxfusion-test-domain-" + std::to_string(domain) + ".lock";
    const int fd = open(lock_path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (flock(fd, LOCK_EX | LOCK_NB) == 0) {
      domain_id_ = domain;
      lock_fd_ = fd;
      break;
    }
    close(fd);
  }
  if (lock_fd_ < 0) throw std::runtime_error("no free DDS domain id for the test");
  log_dir_ = std::string(PROXFUSION_BINARY_DIR) + "/test-logs/" + name + "-" + std::to_string(getpid());
  make_dirs(log_dir_);
}

TestSystem::~TestSystem() {
  // Reverse start order, all asked at once.
  for (auto it = order_.rbegin(); it != order_.rend(); ++it) {
    auto& process = processes_[*it];
    if (process) process->send_signal(SIGTERM);
  }
  for (auto it = order_.rbegin(); it != order_.rend(); ++it) {
    auto& process = processes_[*it];
    if (process) process->terminate(std::chrono::seconds(5));
  }
  processes_.clear();
  node_.reset();
  // Processes the test killed hard left their shared memory behind; the test's processes all
  // gone, their ports are nobody's any more (port numbers are per domain, and the domain is ours).
  clean_dead_fastdds_shm(true);
  if (lock_fd_ >= 0) close(lock_fd_);
}

std::vector<std::string> TestSystem::environment() const {
  return {"PROXFUSION_DOMAIN_ID=" + std::to_string(domain_id_), "PROXFUSION_DDS_PARTICIPANT_PROFILE=loopback",
          "PROXFUSION_DDS_PROFILES=" + profiles_file()};
}

launch::Process& TestSystem::start(const std::string& name, const std::string& executable,
                                   const std::vector<std::string>& args) {
  if (processes_.count(name) && processes_[name] && processes_[name]->running()) {
    throw std::logic_error("process " + name + " is already running");
  }
  launch::ProcessSpec spec;
  spec.name = name;
  spec.executable = executable.find('/') == std::string::npos ? bin_dir() + "/" + executable : executable;
  spec.args = args;
  spec.env = environment();
  spec.log_path = log_dir_ + "/" + name + ".log";
  if (!processes_.count(name)) order_.push_back(name);
  processes_[name] = launch::Process::spawn(spec);
  return *processes_[name];
}

launch::Process& TestSystem::start_service(const std::string& name, const std::string& executable,
                                           const std::string& shipped_config, const std::string& overrides,
                                           const std::vector<std::string>& wrapper) {
  const std::string shipped = source_dir() + "/deploy/config/" + shipped_config;
  std::vector<std::string> args = {"--config", shipped};
  if (!overrides.empty()) {
    args.push_back("--override");
    args.push_back(write_file(name + ".override.textproto", overrides + "\n"));
  }
  if (wrapper.empty()) return start(name, executable, args);
  std::vector<std::string> wrapped(wrapper.begin() + 1, wrapper.end());
  wrapped.push_back(executable.find('/') == std::string::npos ? bin_dir() + "/" + executable : executable);
  wrapped.insert(wrapped.end(), args.begin(), args.end());
  return start(name, wrapper.front(), wrapped);
}

void TestSystem::start_experiment_services() {
  start_service("robot_sim", "robot_sim", "robot_sim.textproto");
  start_service("camera_capture", "camera_capture", "camera_capture.textproto");
  start_service("artag_extrinsics", "artag_extrinsics", "artag_extrinsics.textproto");
  start_service("perception", "perception", "perception.textproto");
  start_service("finger_sensing", "finger_sensing", "finger_sensing.textproto");
  start_service("calibration", "calibration", "calibration.textproto", "state_dir: \"" + log_dir_ + "/state\"\n");
  start_service("exploration", "exploration", "exploration.textproto");
}

launch::Process& TestSystem::process(const std::string& name) {
  auto it = processes_.find(name);
  if (it == processes_.end() || !it->second) throw std::logic_error("no process " + name);
  return *it->second;
}

int TestSystem::stop(const std::string& name, std::chrono::milliseconds grace) {
  return process(name).terminate(grace);
}

DdsNode& TestSystem::node() {
  if (!node_) {
    DdsOptions options;
    options.domain_id = domain_id_;
    options.profiles_file = profiles_file();
    options.participant_profile = "loopback";
    options.participant_name = "test/" + name_;
    options.log_peers = false;  // the services log theirs
    node_ = std::make_unique<DdsNode>(options, executor_, diagnostics_);
  }
  return *node_;
}

bool TestSystem::wait_for(const std::function<bool()>& done, std::chrono::milliseconds timeout, bool allow_exits) {
  // A test's wait is a wall-time budget for the services, as a goal's is: scaled the same way
  // (PROXFUSION_TIME_BUDGET_SCALE; 1 in the release build).
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::milliseconds>(timeout * time_budget_scale());
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    if (!allow_exits) {
      for (auto& [name, process] : processes_) {
        if (process && !process->running()) return done();
      }
    }
    executor_.spin_until(done, std::chrono::milliseconds(20));
  }
  return true;
}

std::string TestSystem::write_file(const std::string& name, const std::string& content) const {
  const std::string path = log_dir_ + "/" + name;
  std::ofstream out(path);
  out << content;
  return path;
}

std::string TestSystem::logs(size_t lines) const {
  std::ostringstream out;
  for (const std::string& name : order_) {
    std::ifstream in(log_dir_ + "/" + name + ".log");
    std::deque<std::string> tail;
    std::string line;
    while (std::getline(in, line)) {
      tail.push_back(line);
      if (tail.size() > lines) tail.pop_front();
    }
    out << "---- " << name << ".log (last " << tail.size() << " lines)\n";
    for (const auto& l : tail) out << l << "\n";
  }
  return out.str();
}

}  // namespace proxfusion::testing
