// The plain-frame path (PlainRgbdFrame on qos `frames`: data-sharing between processes on one
// host, writer loans, the reader reading in place in the writer's pool) survives kill -9 of
// either end: a reader killed hard (holding loans) must not wedge the writer (the writer does not
// wait for readers), its successor must get frames, and a reader must get the frames of a writer
// that was killed and started again. A reader that holds a frame longer than the writer's pool
// lasts is told so by the frame's check. Run with the profiles that carry it here: `loopback`
// (UDP only: data-sharing does not need the transports) and `local` (shared memory only).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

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

// Data-sharing segments (writers' pools, readers' notifications), in /dev/shm.
std::set<std::string> datasharing_segments() {
  std::set<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator("/dev/shm")) {
    const std::string name = entry.path().filename().string();
    if (name.find("datasharing") != std::string::npos) names.insert(name);
  }
  return names;
}

class FrameSharingRestart : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("proxfusion_frame_sharing_" + GetParam() + "_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
    domain_ = std::to_string(150 + (getpid() + (GetParam() == "local" ? 1 : 0)) % 80);
  }
  std::unique_ptr<launch::Process> start(const std::string& role, const std::string& name,
                                         std::vector<std::string> extra = {}) {
    std::vector<std::string> args{
        "--role",    role,         "--name",     name,
        "--status",  status(name), "--domain",   domain_,
        "--profile", GetParam(),   "--profiles", std::string(PROXFUSION_SOURCE_DIR) + "/deploy/dds/profiles.xml"};
    args.insert(args.end(), extra.begin(), extra.end());
    launch::ProcessSpec spec{
        name, std::string(PROXFUSION_BIN_DIR) + "/frame_sharing_peer", args, {}, (dir_ / (name + ".log")).string(),
        false};
    return launch::Process::spawn(spec);
  }
  std::string status(const std::string& name) const { return (dir_ / (name + ".status")).string(); }
  // A peer's status and the end of its log, for a failure message.
  std::string describe(const std::string& name) const {
    std::ostringstream out;
    out << "\n" << name << " status:";
    for (const auto& [key, value] : read_status(status(name))) out << " " << key << "=" << value;
    std::ifstream log(dir_ / (name + ".log"));
    std::vector<std::string> lines;
    for (std::string line; std::getline(log, line);) lines.push_back(line);
    out << "\n" << name << " log (last " << std::min<size_t>(lines.size(), 15) << " of " << lines.size() << " lines):";
    for (size_t i = lines.size() > 15 ? lines.size() - 15 : 0; i < lines.size(); ++i) out << "\n  " << lines[i];
    return out.str();
  }
  std::filesystem::path dir_;
  std::string domain_;
};

TEST_P(FrameSharingRestart, EitherEndKilledHardAndRestartedCarriesFramesAgain) {
  const std::set<std::string> segments_before = datasharing_segments();
  auto w1 = start("write", "w1");
  auto r1 = start("read", "r1");
  const auto received_at_least = [](double n) {
    return [n](const auto& s) { return s.count("received") && s.at("received") >= n; };
  };
  ASSERT_GE(wait_for(status("r1"), received_at_least(15), 30s), 0)
      << "the first reader got no frames" << describe("w1") << describe("r1");
  // A new one (tests running beside this one may clean up stale ones meanwhile).
  const std::set<std::string> segments_now = datasharing_segments();
  EXPECT_TRUE(std::any_of(segments_now.begin(), segments_now.end(), [&](const std::string& name) {
    return segments_before.count(name) == 0;
  })) << "no new data-sharing segment in /dev/shm";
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
  ASSERT_GE(reader_back_s, 0) << "a reader started after a reader was killed got no frames" << describe("w1")
                              << describe("r2");

  // The writer dies; its successor's frames reach the reader that stayed.
  w1->send_signal(SIGKILL);
  w1->wait_for_exit(5s);
  auto w2 = start("write", "w2");
  const double writer_back_s = wait_for(
      status("r2"), [](const auto& s) { return s.count("from_w2") && s.at("from_w2") >= 15; }, 20s);
  ASSERT_GE(writer_back_s, 0) << "the reader got no frames from a writer started after one was killed" << describe("w2")
                              << describe("r2");
  const auto r2_status = read_status(status("r2"));
  EXPECT_EQ(r2_status.at("corrupt"), 0);
  EXPECT_EQ(r2_status.at("torn"), 0) << "a reader that keeps up read a frame the writer had reused";
  auto w2_status = read_status(status("w2"));
  std::cout << "[" << GetParam() << "] reader restarted: 15 frames after " << reader_back_s
            << " s; writer restarted: 15 frames from it after " << writer_back_s
            << " s (its participant and writer took " << w2_status["startup_s"] << " s to make; it matched the reader "
            << w2_status["first_matched_s"] << " s later)"
            << "; writer after its reader's kill: " << after_kill.at("written") - written_at_kill << " frames in 2 s, "
            << after_kill.at("failed") << " failed, max publish " << after_kill.at("max_publish_ms")
            << " ms; second writer: " << w2_status["lent"] << " lent of " << w2_status["written"] << "\n";
  w2->terminate(2s);
  r2->terminate(2s);
  std::filesystem::remove_all(dir_);
}

// The reader reads the writer's own memory: holding each frame 400 ms while the writer goes on at
// 60 Hz (a frame lasts 6 writer periods, 100 ms there: README, "Performance"), the frames come
// out torn, and the check says so; none that it calls intact is corrupt. A copy would never be
// torn, so this also shows the frames are read in place.
TEST_P(FrameSharingRestart, AReaderHoldingAFrameLongerThanThePoolLastsIsToldItWasOverwritten) {
  auto w = start("write", "w", {"--rate", "60"});
  auto r = start("read", "r", {"--hold-ms", "400"});
  const double seconds = wait_for(
      status("r"), [](const auto& s) { return s.count("torn") && s.at("torn") >= 3; }, 30s);
  ASSERT_GE(seconds, 0) << "no held frame was reported overwritten";
  const auto r_status = read_status(status("r"));
  EXPECT_EQ(r_status.at("corrupt"), 0);
  std::cout << "[" << GetParam() << "] held 400 ms at 60 Hz: " << r_status.at("torn") << " torn, "
            << r_status.at("received") << " intact, " << r_status.at("corrupt") << " corrupt\n";
  r->terminate(2s);
  w->terminate(2s);
}

// A reader reading in place keeps up with a fast writer and does not stop. What it guards: Fast
// DDS takes its reader lock around the listener (where samples are taken and lent), and the
// executor gives loans back through the same lock; while the loan keeper held its own mutex
// across return_loan, the two threads could deadlock (a 400 Hz run of these peers stopped for good
// after ~10 000 frames, 2026-12-22; frame_to_objects_bench's perception stopped in 3 of 34 runs
// beside the demo). The race is rare: against that code this test passed in three runs (two of
// 15 s, one of 30 s), so it is a soak check, not a proof. 12 s at 500 Hz, `loopback` only (the
// reader's side does not depend on the transports); the count received must grow every 3 s.
TEST_P(FrameSharingRestart, AReaderReadingInPlaceKeepsUpWithAFastWriter) {
  if (GetParam() != "loopback") GTEST_SKIP() << "the reader's side does not depend on the transports";
  auto w = start("write", "w", {"--rate", "500"});
  auto r = start("read", "r");
  ASSERT_GE(wait_for(
                status("r"), [](const auto& s) { return s.count("received") && s.at("received") > 0; }, 20s),
            0);
  double last = read_status(status("r")).at("received");
  for (int period = 0; period < 4; ++period) {
    std::this_thread::sleep_for(3s);
    const double now = read_status(status("r")).at("received");
    ASSERT_GT(now, last) << "the reader stopped receiving after " << last << " frames";
    last = now;
  }
  const auto r_status = read_status(status("r"));
  const auto w_status = read_status(status("w"));
  EXPECT_EQ(r_status.at("corrupt"), 0);
  std::cout << "[" << GetParam() << "] 12 s at 500 Hz: " << r_status.at("received") << " received of "
            << w_status.at("written") << " written, " << r_status.at("torn") << " torn\n";
  r->terminate(2s);
  w->terminate(2s);
}

INSTANTIATE_TEST_SUITE_P(Profiles, FrameSharingRestart, ::testing::Values("loopback", "local"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace proxfusion
