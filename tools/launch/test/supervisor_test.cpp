#include "proxfusion/launch/supervisor.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <thread>

#include "proxfusion/common/config.h"

namespace proxfusion::launch {
namespace {

pb::LaunchSystem parse(const std::string& text) {
  pb::LaunchSystem system;
  ConfigFile::parse(text, "system.textproto", &system);
  return system;
}

SupervisorOptions options_in(const std::string& name) {
  SupervisorOptions options;
  options.log_dir = std::string(::testing::TempDir()) + "/supervisor_" + name + "_" + std::to_string(getpid());
  return options;
}

TEST(Supervisor, RestartsACrashingServiceUntilItsLimit) {
  const auto system = parse(R"(
    service { name: "crasher" executable: "/bin/sh" args: "-c" args: "exit 1"
              max_restarts: 2 restart_backoff_s: 0 }
    service { name: "main" executable: "/bin/sh" args: "-c" args: "sleep 1; exit 7" exit_ends_system: true }
  )");
  Supervisor supervisor(system, options_in("restart"));
  EXPECT_EQ(supervisor.run(), 7);
  EXPECT_EQ(supervisor.restarts("crasher"), 2);
}

TEST(Supervisor, CleanExitIsNotRestartedOnFailurePolicy) {
  const auto system = parse(R"(
    service { name: "once" executable: "/bin/sh" args: "-c" args: "exit 0" restart_backoff_s: 0 }
    service { name: "main" executable: "/bin/sh" args: "-c" args: "sleep 0.5" exit_ends_system: true }
  )");
  Supervisor supervisor(system, options_in("clean"));
  EXPECT_EQ(supervisor.run(), 0);
  EXPECT_EQ(supervisor.restarts("once"), 0);
}

TEST(Supervisor, StopEndsTheSystemAndStopsItsServices) {
  const auto system = parse(R"(
    service { name: "long" executable: "/bin/sleep" args: "30" }
  )");
  Supervisor supervisor(system, options_in("stop"));
  // Asked to stop before or while it starts: it must still stop what it started.
  std::thread stopper([&] { supervisor.stop(); });
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(supervisor.run(), 0);
  stopper.join();
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
}

TEST(Supervisor, RejectsDuplicateNamesAndUnknownOrder) {
  EXPECT_THROW(Supervisor(parse(R"(service { name: "a" executable: "/bin/true" }
                                   service { name: "a" executable: "/bin/true" })"),
                          options_in("dup")),
               std::invalid_argument);
  EXPECT_THROW(Supervisor(parse(R"(service { name: "a" executable: "/bin/true" after: "b" })"), options_in("order")),
               std::invalid_argument);
  EXPECT_THROW(Supervisor(parse(R"(service { name: "a" executable: "no-such-program" })"), options_in("missing")),
               std::invalid_argument);
}

}  // namespace
}  // namespace proxfusion::launch

namespace proxfusion::launch {
namespace {
TEST(Supervisor, AFailingMainServiceIsRestartedBeforeItEndsTheSystem) {
  const std::string marker = std::string(::testing::TempDir()) + "/second_life_" + std::to_string(getpid());
  std::remove(marker.c_str());
  // First life fails; the second finds the marker and exits cleanly, which ends the system.
  const auto system = parse(R"(
    service { name: "main" executable: "/bin/sh" args: "-c"
              args: "if [ -f )" +
                            marker + R"( ]; then exit 0; fi; touch )" + marker + R"(; exit 3"
              exit_ends_system: true restart_backoff_s: 0 max_restarts: 2 }
  )");
  Supervisor supervisor(system, options_in("main_restart"));
  EXPECT_EQ(supervisor.run(), 0);
  EXPECT_EQ(supervisor.restarts("main"), 1);
}
}  // namespace
}  // namespace proxfusion::launch
