// The serial link against a pseudo-terminal that plays recorded lines, malformed lines, a device
// that disappears and comes back (on another pty, behind the same symlink, as udev names do) and
// a device that goes silent.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include "proxfusion/finger_sensing/serial_link.h"
#include "pty.h"

namespace proxfusion::finger_sensing {
namespace {

using namespace std::chrono_literals;
using testing::Pty;

std::string frame(uint32_t sequence, uint32_t base = 2000) {
  std::string line = std::to_string(sequence);
  for (int i = 0; i < kSensors; ++i) line += " " + std::to_string(base + i);
  return line + "\r\n";
}

std::string read_recording() {
  std::ifstream in(std::string(PROXFUSION_SOURCE_DIR) + "/services/finger_sensing/test/data/board_recording.txt",
                   std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

struct Fixture {
  std::string link_path = ::testing::TempDir() + "/finger_pty_test_" + std::to_string(getpid());
  Executor executor;
  Diagnostics diagnostics;
  std::vector<RawSample> samples;

  SerialSettings settings(double silence_timeout_s = 0.0) const {
    SerialSettings s;
    s.device = link_path;
    s.baud = 115200;
    s.reconnect_period_s = 0.05;
    s.silence_timeout_s = silence_timeout_s;
    return s;
  }
  SampleHandler handler() {
    return [this](const RawSample& sample) { samples.push_back(sample); };
  }
  bool wait(const std::function<bool()>& done, std::chrono::milliseconds timeout = 5s) {
    return executor.spin_until(done, timeout, 5ms);
  }
  uint64_t counter(const std::string& name) const { return diagnostics.value("serial/" + name); }
};

TEST(SerialLinkPty, PlaysARecordingAndCountsEveryMalformedLine) {
  Fixture f;
  Pty pty(f.link_path);
  SerialLink link(f.settings(), f.executor, f.diagnostics, f.handler());
  ASSERT_TRUE(f.wait([&] { return link.connected(); }));
  pty.close_slave();

  const StampNs before = wall_now_ns();
  const std::string recording = read_recording();
  pty.write_text(recording);
  ASSERT_TRUE(f.wait([&] { return f.samples.size() == 120; })) << f.samples.size();
  EXPECT_EQ(f.counter("comment_lines"), 2u);
  EXPECT_EQ(f.samples.front().sequence, 1000u);
  EXPECT_EQ(f.samples.back().sequence, 1119u);
  // The first recorded frame, field by field.
  const uint32_t first[kSensors] = {2558, 2269, 2258, 2568, 2376, 2554, 2526, 2217,
                                    2311, 2359, 2733, 2872, 2073, 2088, 2282, 2042};
  for (int i = 0; i < kSensors; ++i) EXPECT_EQ(f.samples.front().counts[i], first[i]) << i;
  const StampNs after = wall_now_ns();
  for (size_t k = 0; k < f.samples.size(); ++k) {
    // Host clock at arrival, less the line's ~8 ms on the wire at 115200 baud; strictly increasing.
    EXPECT_GE(f.samples[k].stamp, before - 20'000'000);
    EXPECT_LE(f.samples[k].stamp, after);
    if (k > 0) {
      EXPECT_GT(f.samples[k].stamp, f.samples[k - 1].stamp);
    }
  }

  // Malformed input of every kind; the link keeps reading.
  f.samples.clear();
  pty.write_text(frame(1120));
  pty.write_text("garbage\r\n");                                             // not numbers
  pty.write_text("1121 2000 2001 2002\r\n");                                 // short frame
  pty.write_text(frame(1121).substr(0, frame(1121).size() - 2) + " 9\r\n");  // 18 fields
  pty.write_text(std::string(300, '7') + "\r\n");                            // longer than max_line_length
  pty.write_text("1121 70000" + frame(0).substr(frame(0).find(' ') + 5));    // count above 65535
  pty.write_text(std::string("\x00\x13\xfe\x80", 4) + "\n");                 // line noise
  pty.write_text(frame(1121));
  pty.write_text(frame(1121));  // the same frame twice
  pty.write_text(frame(1125));  // 3 frames lost
  // A frame split across two writes arrives whole.
  const std::string split = frame(1126);
  pty.write_text(split.substr(0, 20));
  std::this_thread::sleep_for(20ms);  // not a wait for a condition: it makes the two reads
  pty.write_text(split.substr(20));
  ASSERT_TRUE(f.wait([&] { return f.samples.size() == 4; })) << f.samples.size();
  EXPECT_EQ(f.samples[0].sequence, 1120u);
  EXPECT_EQ(f.samples[1].sequence, 1121u);
  EXPECT_EQ(f.samples[2].sequence, 1125u);
  EXPECT_EQ(f.samples[3].sequence, 1126u);
  EXPECT_EQ(f.samples[3].counts[15], 2015u);
  EXPECT_EQ(f.counter("malformed_lines"), 3u);  // garbage, count out of range, line noise
  EXPECT_EQ(f.counter("short_frames"), 1u);
  EXPECT_EQ(f.counter("long_frames"), 1u);
  EXPECT_EQ(f.counter("overlong_lines"), 1u);
  EXPECT_EQ(f.counter("duplicate_frames"), 1u);
  EXPECT_EQ(f.counter("sequence_gaps"), 1u);
  EXPECT_EQ(f.counter("lost_frames"), 3u);
  EXPECT_EQ(f.counter("frames"), 124u);
  EXPECT_EQ(f.counter("disconnects"), 0u);
}

TEST(SerialLinkPty, ReconnectsWhenTheDeviceDisappearsAndComesBack) {
  Fixture f;
  auto pty = std::make_unique<Pty>(f.link_path);
  SerialLink link(f.settings(), f.executor, f.diagnostics, f.handler());
  ASSERT_TRUE(f.wait([&] { return link.connected(); }));
  pty->close_slave();
  pty->write_text(frame(1) + frame(2));
  ASSERT_TRUE(f.wait([&] { return f.samples.size() == 2; }));

  // Unplugged in the middle of a line (once the link has read its first half).
  const std::string half = "3 2000 2001";
  const uint64_t bytes = f.counter("bytes");
  pty->write_text(half);
  ASSERT_TRUE(f.wait([&] { return f.counter("bytes") == bytes + half.size(); }));
  pty->unplug();
  ASSERT_TRUE(f.wait([&] { return !link.connected() && f.counter("disconnects") == 1; }));
  EXPECT_EQ(f.counter("truncated_lines"), 1u);
  // Gone for a while: the link keeps trying.
  ASSERT_TRUE(f.wait([&] { return f.counter("open_failures") >= 2; }));
  EXPECT_FALSE(link.connected());

  // Back, on another pty behind the same name; the board restarted its frame counter.
  pty = std::make_unique<Pty>(f.link_path);
  ASSERT_TRUE(f.wait([&] { return link.connected(); }));
  pty->close_slave();
  EXPECT_EQ(f.counter("connects"), 2u);
  pty->write_text(frame(0, 3000) + frame(1, 3000));
  ASSERT_TRUE(f.wait([&] { return f.samples.size() == 4; }));
  EXPECT_EQ(f.samples[2].sequence, 0u);
  EXPECT_EQ(f.samples[2].counts[0], 3000u);
  EXPECT_EQ(f.counter("sequence_restarts"), 1u);
  EXPECT_GT(f.samples[2].stamp, f.samples[1].stamp);
}

TEST(SerialLinkPty, ReopensADeviceThatGoesSilent) {
  Fixture f;
  Pty pty(f.link_path);
  SerialLink link(f.settings(0.2), f.executor, f.diagnostics, f.handler());
  ASSERT_TRUE(f.wait([&] { return link.connected(); }));
  ASSERT_TRUE(f.wait([&] { return f.counter("silent_reconnects") >= 1; }));
  ASSERT_TRUE(f.wait([&] { return f.counter("connects") >= 2; }));
  // Still the same device: once reopened, frames flow (written until one arrives, since one
  // written while the link is between close and reopen is flushed at the reopen).
  uint32_t sequence = 5;
  ASSERT_TRUE(f.wait([&] {
    if (f.samples.empty() && link.connected()) pty.write_text(frame(sequence++));
    return !f.samples.empty();
  }));
  EXPECT_EQ(f.counter("disconnects"), f.counter("silent_reconnects"));
}

TEST(SerialLinkPty, KeepsRetryingADeviceThatIsNotThere) {
  Fixture f;
  SerialLink link(f.settings(), f.executor, f.diagnostics, f.handler());
  ASSERT_TRUE(f.wait([&] { return f.counter("open_failures") >= 3; }));
  EXPECT_FALSE(link.connected());
  Pty pty(f.link_path);
  ASSERT_TRUE(f.wait([&] { return link.connected(); }));
}

}  // namespace
}  // namespace proxfusion::finger_sensing
