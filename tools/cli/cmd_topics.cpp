// proxfusion topics [--wait SECONDS] [DDS options]
// Lists the topics seen on the domain, with their DDS types and endpoint counts.
#include <iomanip>
#include <iostream>

#include "cli.h"

namespace proxfusion::cli {

int run_topics(Args args) {
  const double wait_s = std::stod(take_option(args, "--wait", "2"));
  DdsOptions options = take_dds_options(args, "proxfusion-cli/topics");
  if (!args.empty()) {
    std::cerr << "usage: proxfusion topics [--wait SECONDS] [--domain N] [--profile NAME] [--profiles FILE]\n";
    return 2;
  }
  Executor executor;
  Diagnostics diagnostics;
  DdsNode node(options, executor, diagnostics);
  // Discovery has no end: give it the time asked for, then print what was seen.
  executor.spin_until([] { return false; }, std::chrono::milliseconds(static_cast<int64_t>(wait_s * 1000)));
  const auto topics = node.discovered_topics();
  size_t width = 5;
  for (const auto& topic : topics) width = std::max(width, topic.name.size());
  std::cout << std::left << std::setw(static_cast<int>(width) + 2) << "TOPIC" << std::setw(52) << "TYPE"
            << "WRITERS  READERS\n";
  for (const auto& topic : topics) {
    std::cout << std::left << std::setw(static_cast<int>(width) + 2) << topic.name << std::setw(52) << topic.type
              << std::setw(9) << topic.writers << topic.readers << "\n";
  }
  if (topics.empty()) std::cerr << "no topics seen on domain " << options.domain_id << " within " << wait_s << " s\n";
  return 0;
}

}  // namespace proxfusion::cli
