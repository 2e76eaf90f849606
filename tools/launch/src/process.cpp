#include "proxfusion/launch/process.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>
#include <thread>

extern char** environ;

namespace proxfusion::launch {

namespace {

bool is_executable(const std::string& path) {
  struct stat info {};
  return stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode) && access(path.c_str(), X_OK) == 0;
}

int decode_status(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

}  // namespace

std::string find_executable(const std::string& name, const std::vector<std::string>& folders) {
  if (name.find('/') != std::string::npos) return name;
  for (const std::string& folder : folders) {
    const std::string candidate = folder + "/" + name;
    if (is_executable(candidate)) return candidate;
  }
  if (const char* path = std::getenv("PATH")) {
    std::stringstream in(path);
    std::string folder;
    while (std::getline(in, folder, ':')) {
      const std::string candidate = folder + "/" + name;
      if (!folder.empty() && is_executable(candidate)) return candidate;
    }
  }
  return {};
}

std::unique_ptr<Process> Process::spawn(const ProcessSpec& spec) {
  const std::string path = find_executable(spec.executable, {});
  if (path.empty() || !is_executable(path)) throw SpawnError(spec.name + ": no executable '" + spec.executable + "'");

  // Everything the child needs is prepared before fork(): after it, only async-signal-safe calls.
  std::vector<std::string> argv_storage{path};
  argv_storage.insert(argv_storage.end(), spec.args.begin(), spec.args.end());
  std::map<std::string, std::string> env_map;
  for (char** e = environ; *e; ++e) {
    const std::string entry = *e;
    const auto eq = entry.find('=');
    if (eq != std::string::npos) env_map[entry.substr(0, eq)] = entry.substr(eq + 1);
  }
  for (const std::string& entry : spec.env) {
    const auto eq = entry.find('=');
    if (eq == std::string::npos) throw SpawnError(spec.name + ": environment entry '" + entry + "' has no '='");
    env_map[entry.substr(0, eq)] = entry.substr(eq + 1);
  }
  std::vector<std::string> env_storage;
  for (const auto& [key, value] : env_map) env_storage.push_back(key + "=" + value);
  std::vector<char*> argv, envp;
  for (auto& s : argv_storage) argv.push_back(s.data());
  argv.push_back(nullptr);
  for (auto& s : env_storage) envp.push_back(s.data());
  envp.push_back(nullptr);

  int log_fd = -1;
  if (!spec.log_path.empty()) {
    log_fd = open(spec.log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (log_fd < 0) throw SpawnError(spec.name + ": cannot open log " + spec.log_path + ": " + std::strerror(errno));
  }
  int status_pipe[2];
  if (pipe2(status_pipe, O_CLOEXEC) != 0) throw SpawnError(spec.name + ": pipe: " + std::strerror(errno));
  const pid_t parent = getpid();

  const pid_t pid = fork();
  if (pid < 0) {
    if (log_fd >= 0) close(log_fd);
    close(status_pipe[0]);
    close(status_pipe[1]);
    throw SpawnError(spec.name + ": fork: " + std::strerror(errno));
  }
  if (pid == 0) {
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);  // the parent died before prctl took effect
    // Signals blocked by the parent (StopSignal) must not stay blocked in the child.
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    if (log_fd >= 0) {
      if (!spec.console) dup2(log_fd, STDOUT_FILENO);
      dup2(log_fd, STDERR_FILENO);
    }
    execve(path.c_str(), argv.data(), envp.data());
    const int error = errno;
    ssize_t ignored = write(status_pipe[1], &error, sizeof(error));
    (void)ignored;
    _exit(127);
  }
  close(status_pipe[1]);
  if (log_fd >= 0) close(log_fd);
  int child_errno = 0;
  const ssize_t n = read(status_pipe[0], &child_errno, sizeof(child_errno));
  close(status_pipe[0]);
  if (n == sizeof(child_errno)) {
    waitpid(pid, nullptr, 0);
    throw SpawnError(spec.name + ": cannot execute " + path + ": " + std::strerror(child_errno));
  }
  setpgid(pid, pid);  // also from the parent, so signalling the group works at once
  return std::unique_ptr<Process>(new Process(spec, pid));
}

Process::~Process() {
  if (running()) terminate(std::chrono::milliseconds(2000));
}

bool Process::running() {
  if (exit_code_) return false;
  int status = 0;
  const pid_t r = waitpid(pid_, &status, WNOHANG);
  if (r == pid_) {
    exit_code_ = decode_status(status);
    return false;
  }
  return r == 0;
}

std::optional<int> Process::exit_code() {
  running();
  return exit_code_;
}

bool Process::wait_for_exit(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (running()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

void Process::send_signal(int sig) {
  if (running()) kill(-pid_, sig);
}

int Process::terminate(std::chrono::milliseconds grace) {
  send_signal(SIGTERM);
  if (!wait_for_exit(grace)) {
    send_signal(SIGKILL);
    wait_for_exit(std::chrono::milliseconds(5000));
  }
  return exit_code_.value_or(-1);
}

}  // namespace proxfusion::launch
