// The serial line format (README), the line splitter and the frame counter.
#include <gtest/gtest.h>

#include "proxfusion/finger_sensing/serial_link.h"

namespace proxfusion::finger_sensing {
namespace {

std::string frame(uint64_t sequence, uint32_t first = 2000, const std::string& sep = " ") {
  std::string line = std::to_string(sequence);
  for (int i = 0; i < kSensors; ++i) line += sep + std::to_string(first + i);
  return line;
}

TEST(SerialLine, ParsesASequenceNumberAndSixteenCounts) {
  const ParsedLine parsed = parse_frame_line(frame(42));
  ASSERT_EQ(parsed.kind, LineKind::kFrame) << parsed.problem;
  EXPECT_EQ(parsed.sequence, 42u);
  for (int i = 0; i < kSensors; ++i) EXPECT_EQ(parsed.counts[i], 2000u + i);
}

TEST(SerialLine, AcceptsSpacesTabsCommasAndACarriageReturn) {
  EXPECT_EQ(parse_frame_line(frame(1, 0, ",")).kind, LineKind::kFrame);
  EXPECT_EQ(parse_frame_line(frame(1, 0, "\t")).kind, LineKind::kFrame);
  EXPECT_EQ(parse_frame_line(frame(1, 0, " ,  ")).kind, LineKind::kFrame);
  EXPECT_EQ(parse_frame_line("  " + frame(1) + " \r").kind, LineKind::kFrame);
  EXPECT_EQ(parse_frame_line(frame(4294967295u, 65535 - 15)).kind, LineKind::kFrame);
  EXPECT_EQ(parse_frame_line(frame(0, 0)).counts[0], 0u);
}

TEST(SerialLine, TellsEveryKindOfBadLineApart) {
  EXPECT_EQ(parse_frame_line("").kind, LineKind::kEmpty);
  EXPECT_EQ(parse_frame_line(" \r").kind, LineKind::kEmpty);
  EXPECT_EQ(parse_frame_line("# RM-Baxter v2.1 ready").kind, LineKind::kComment);
  EXPECT_EQ(parse_frame_line("12 2000 2001").kind, LineKind::kShortFrame);
  EXPECT_EQ(parse_frame_line(frame(1) + " 7").kind, LineKind::kLongFrame);
  EXPECT_EQ(parse_frame_line(frame(1) + "x").kind, LineKind::kMalformed);
  EXPECT_EQ(parse_frame_line("-1" + frame(1).substr(1)).kind, LineKind::kMalformed);
  EXPECT_EQ(parse_frame_line(frame(1, 65530)).kind, LineKind::kMalformed) << "count above 65535";
  EXPECT_EQ(parse_frame_line(frame(4294967296ull)).kind, LineKind::kMalformed) << "sequence above 2^32 - 1";
  EXPECT_EQ(parse_frame_line(frame(12345678901ull)).kind, LineKind::kMalformed);
  EXPECT_EQ(parse_frame_line("\x01\x02garbage\xff").kind, LineKind::kMalformed);
  const ParsedLine bad = parse_frame_line("12 20a0");
  EXPECT_NE(bad.problem.find("column 6"), std::string::npos) << bad.problem;
}

TEST(LineSplitter, SplitsAcrossReadsAndDropsOverlongLines) {
  LineSplitter splitter(16);
  std::vector<std::pair<std::string, bool>> lines;
  std::vector<size_t> wire;
  const auto on_line = [&](std::string_view line, bool overlong, size_t bytes) {
    lines.emplace_back(std::string(line), overlong);
    wire.push_back(bytes);
  };
  const std::string stream = "abc\r\nde";
  splitter.feed(stream.data(), stream.size(), on_line);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].first, "abc\r");
  EXPECT_EQ(wire[0], 5u);
  const std::string more = "f\n0123456789abcdefXYZ\nok\n";
  splitter.feed(more.data(), more.size(), on_line);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[1].first, "def");
  EXPECT_TRUE(lines[2].second) << "longer than 16 bytes";
  EXPECT_EQ(lines[3].first, "ok");
  EXPECT_FALSE(splitter.discard_partial());
  splitter.feed("part", 4, on_line);
  EXPECT_TRUE(splitter.discard_partial());
}

TEST(SequenceTracker, CountsGapsDuplicatesRestartsAndWraps) {
  SequenceTracker tracker;
  using E = SequenceTracker::Event;
  EXPECT_EQ(tracker.observe(10).event, E::kFirst);
  EXPECT_EQ(tracker.observe(11).event, E::kNext);
  const auto gap = tracker.observe(15);
  EXPECT_EQ(gap.event, E::kGap);
  EXPECT_EQ(gap.lost, 3u);
  EXPECT_EQ(tracker.observe(15).event, E::kDuplicate);
  EXPECT_EQ(tracker.observe(16).event, E::kNext);
  EXPECT_EQ(tracker.observe(0).event, E::kRestart) << "the board rebooted";
  EXPECT_EQ(tracker.observe(1).event, E::kNext);
  EXPECT_EQ(tracker.observe(4294967295u).event, E::kRestart);
  EXPECT_EQ(tracker.observe(0).event, E::kNext) << "the counter wraps";
}

TEST(SerialLink, RefusesAnEmptyDeviceOrAnOddBaudRate) {
  Executor executor;
  Diagnostics diagnostics;
  SerialSettings settings;
  EXPECT_THROW(SerialLink(settings, executor, diagnostics, [](const RawSample&) {}), std::invalid_argument);
  settings.device = "/dev/null";
  settings.baud = 12345;
  EXPECT_THROW(SerialLink(settings, executor, diagnostics, [](const RawSample&) {}), std::invalid_argument);
  EXPECT_TRUE(is_supported_baud(115200));
  EXPECT_TRUE(is_supported_baud(921600));
  EXPECT_FALSE(is_supported_baud(100000));
}

}  // namespace
}  // namespace proxfusion::finger_sensing
