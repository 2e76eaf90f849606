// proxfusion topics [--wait SECONDS] [DDS options]
// Lists the topics seen on the domain, with their DDS types and endpoint counts.
#include <iomanip>
#include <iostream>

#include "cli.h"

namespace proxfusion::cli {

namespace {

constexpr const char* kUsage =
    "usage: proxfusion topics [--wait SECONDS] [--domain N] [--profile NAME] [--profiles FILE]\n"
    "  the topics seen on the domain within --wait (2 s), with their DDS types and endpoint counts\n";

int run_topics(Args args) {
  const std::string wait_text = take_option(args, "--wait", "2");
  const std::chrono::milliseconds wait = to_duration("--wait", wait_text);
  DdsOptions options = take_dds_options(args, "proxfusion-cli/topics");
  expect_positional(args, 0, "");
  Executor executor;
  Diagnostics diagnostics;
  DdsNode node(options, executor, diagnostics);
  // Discovery has no end: give it the time asked for, then print what was seen.
  executor.spin_until([] { return false; }, wait);
  const auto topics = node.discovered_topics();
  size_t width = 5;
  for (const auto& topic : topics) width = std::max(width, topic.name.size());
  std::cout << std::left << std::setw(static_cast<int>(width) + 2) << "TOPIC" << std::setw(52) << "TYPE"
            << "WRITERS  READERS\n";
  for (const auto& topic : topics) {
    std::cout << std::left << std::setw(static_cast<int>(width) + 2) << topic.name << std::setw(52) << topic.type
              << std::setw(9) << topic.writers << topic.readers << "\n";
  }
  if (topics.empty())
    std::cerr << "no topics seen on domain " << options.domain_id << " within " << wait_text << " s\n";
  return 0;
}

}  // namespace

const Command kTopicsCommand = {"topics", "list the topics seen on the DDS domain, with their types", kUsage,
                                run_topics};

}  // namespace proxfusion::cli
