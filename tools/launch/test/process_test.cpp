#include "proxfusion/launch/process.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <thread>

namespace proxfusion::launch {
namespace {

using namespace std::chrono_literals;

std::string temp_log(const std::string& name) {
  const std::string path = std::string(::testing::TempDir()) + "/" + name + "_" + std::to_string(getpid()) + ".log";
  std::remove(path.c_str());
  return path;
}

std::string read_all(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(Process, RunsAProgramAndReportsItsExitCode) {
  ProcessSpec spec{"sh", "/bin/sh", {"-c", "echo hello; exit 3"}, {}, temp_log("exit"), false};
  auto process = Process::spawn(spec);
  ASSERT_TRUE(process->wait_for_exit(5s));
  EXPECT_EQ(process->exit_code(), 3);
  EXPECT_EQ(read_all(spec.log_path), "hello\n");
}

TEST(Process, PassesExtraEnvironment) {
  ProcessSpec spec{
      "sh", "/bin/sh", {"-c", "echo $PROXFUSION_TEST_VALUE"}, {"PROXFUSION_TEST_VALUE=42"}, temp_log("env"), false};
  auto process = Process::spawn(spec);
  ASSERT_TRUE(process->wait_for_exit(5s));
  EXPECT_EQ(read_all(spec.log_path), "42\n");
}

TEST(Process, MissingExecutableIsASpawnError) {
  ProcessSpec spec{"nothing", "/nonexistent/program", {}, {}, "", false};
  EXPECT_THROW(Process::spawn(spec), SpawnError);
}

TEST(Process, TerminateStopsAProgramThatIgnoresNothing) {
  ProcessSpec spec{"sleep", "/bin/sleep", {"30"}, {}, temp_log("sleep"), false};
  auto process = Process::spawn(spec);
  EXPECT_TRUE(process->running());
  EXPECT_EQ(process->terminate(2s), 128 + SIGTERM);
}

TEST(Process, TerminateKillsAProgramThatIgnoresSigterm) {
  ProcessSpec spec{"stubborn",           "/bin/sh", {"-c", "trap '' TERM; echo ready; sleep 30 & wait"}, {},
                   temp_log("stubborn"), false};
  auto process = Process::spawn(spec);
  // The trap must be in place before the signal is sent.
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (read_all(spec.log_path).find("ready") == std::string::npos && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(1ms);
  }
  EXPECT_EQ(process->terminate(200ms), 128 + SIGKILL);
}

TEST(FindExecutable, SearchesFoldersThenPath) {
  EXPECT_EQ(find_executable("sh", {"/nonexistent"}), "/usr/bin/sh");
  EXPECT_EQ(find_executable("no-such-program-anywhere", {}), "");
  EXPECT_EQ(find_executable("./relative", {}), "./relative");
}

}  // namespace
}  // namespace proxfusion::launch
