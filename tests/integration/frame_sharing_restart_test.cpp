// The plain-frame path (PlainRgbdFrame on qos `frames`: data-sharing between processes on one
// host, writer loans) survives kill -9 of either end: a reader killed hard must not wedge the
// writer (data-sharing does not reuse a sample a reader has not taken), its successor must get
// frames, and a reader must get the frames of a writer that was killed and started again. Run
// with the profiles that carry it here: `loopback` (UDP only: data-sharing does not need the
// transports) and `local` (shared memory only).
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "proxfusion/launch/process.h"

namespace proxfusion {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

std::map<std::string, double> read_status(const std::string& path) {
  std::map<std::string, double> values;
  std::ifstream in(path);
  std::string key;
  double value;
  while (in >> key >> value) values[key] = value;
  return values;
}

// Seconds until `predicate(status of path)` holds, or a negative number after `timeout`.
template <class Predicate>
double wait_for(const std::string& path, Predicate predicate, std::chrono::seconds timeout) {
  const auto start = Clock::now();
  while (Clock::now() - start < timeout) {
    if (predicate(read_status(path))) return std::chrono::duration<double>(Clock::now() - start).count();
    std::this_thread::sleep_for(50ms);
  }
  return -1.0;
}

// Data-sharing segments of writers, in /dev/shm.
size_t count_datasharing_segments() {
  size_t count = 0;
  for (const auto& entry : std::filesystem::directory_iterator("/dev/shm")) {
    if (entry.path().filename().string().find("datasharing") != std::string::npos) ++count;
  }
  return count;
}

class FrameSharingRestart : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("proxfusion_frame_sharing_" + GetParam() + "_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
    domain_ = std::to_string(150 + (getpid() + (GetParam() == "local" ? 1 : 0)) % 80);
  }
  std::unique_ptr<launch::Process> start(const std::string& role, const std::string& name) {
    launch::ProcessSpec spec{
        name,
        std::string(PROXFUSION_BIN_DIR) + "/frame_sharing_peer",
        {"--role", role, "--name", name, "--status", status(name), "--domain", domain_, "--profile", GetParam(),
         "--profiles", std::string(PROXFUSION_SOURCE_DIR) + "/deploy/dds/profiles.xml"},
        {},
        (dir_ / (name + ".log")).string(),
        false};
    return launch::Process::spawn(spec);
  }
  std::string status(const std::string& name) const { return (dir_ / (name + ".status")).string(); }
  std::filesystem::path dir_;
  std::string domain_;
};

TEST_P(FrameSharingRestart, EitherEndKilledHardAndRestartedCarriesFramesAgain) {
  const size_t segments_before = count_datasharing_segments();
  auto w1 = start("write", "w1");
  auto r1 = start("read", "r1");
  const auto received_at_least = [](double n) {
    return [n](const auto& s) { return s.count("received") && s.at("received") >= n; };
  };
  ASSERT_GE(wait_for(status("r1"), received_at_least(15), 30s), 0) << "the first reader got no frames";
  EXPECT_GT(count_datasharing_segments(), segments_before) << "no data-sharing segment in /dev/shm";
  auto w1_status = read_status(status("w1"));
  EXPECT_GT(w1_status["lent"], 0) << "the writer lent no sample";
  EXPECT_EQ(read_status(status("r1"))["corrupt"], 0);

  // The reader dies holding whatever it held; the writer goes on at its rate.
  r1->send_signal(SIGKILL);
  r1->wait_for_exit(5s);
  const double written_at_kill = read_status(status("w1"))["written"];
  std::this_thread::sleep_for(2s);
  const auto after_kill = read_status(status("w1"));
  EXPECT_GE(after_kill.at("written") - written_at_kill, 30) << "the writer slowed down after its reader died";
  auto r2 = start("read", "r2");
  const double reader_back_s = wait_for(status("r2"), received_at_least(15), 20s);
  ASSERT_GE(reader_back_s, 0) << "a reader started after a reader was killed got no frames";

  // The writer dies; its successor's frames reach the reader that stayed.
  w1->send_signal(SIGKILL);
  w1->wait_for_exit(5s);
  auto w2 = start("write", "w2");
  const double writer_back_s = wait_for(
      status("r2"), [](const auto& s) { return s.count("from_w2") && s.at("from_w2") >= 15; }, 20s);
  ASSERT_GE(writer_back_s, 0) << "the reader got no frames from a writer started after one was killed";
  const auto r2_status = read_status(status("r2"));
  EXPECT_EQ(r2_status.at("corrupt"), 0);
  auto w2_status = read_status(status("w2"));
  std::cout << "[" << GetParam() << "] reader restarted: 15 frames after " << reader_back_s
            << " s; writer restarted: 15 frames from it after " << writer_back_s
            << " s; writer after its reader's kill: " << after_kill.at("written") - written_at_kill
            << " frames in 2 s, " << after_kill.at("failed") << " failed, max publish "
            << after_kill.at("max_publish_ms") << " ms; second writer: " << w2_status["lent"] << " lent of "
            << w2_status["written"] << "\n";
  w2->terminate(2s);
  r2->terminate(2s);
  std::filesystem::remove_all(dir_);
}

INSTANTIATE_TEST_SUITE_P(Profiles, FrameSharingRestart, ::testing::Values("loopback", "local"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace proxfusion
