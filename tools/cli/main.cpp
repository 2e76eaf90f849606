// proxfusion: the command line of the system. `proxfusion help` lists the commands,
// `proxfusion COMMAND --help` shows one's usage. Exit codes: cli.h.
#include <cstdlib>
#include <iostream>
#include <string>

#include "cli.h"
#include "proxfusion/common/log.h"
#include "proxfusion/common/stop_signal.h"

namespace {

using proxfusion::cli::Command;

const Command* const kCommands[] = {
    &proxfusion::cli::kTopicsCommand,      &proxfusion::cli::kEchoCommand,
    &proxfusion::cli::kDetectTagsCommand,  &proxfusion::cli::kArmCommand,
    &proxfusion::cli::kHealthCommand,      &proxfusion::cli::kSimFingerSamplesCommand,
    &proxfusion::cli::kSimRenderCommand,   &proxfusion::cli::kFingerCalibrateCommand,
    &proxfusion::cli::kBuildModelsCommand, &proxfusion::cli::kSegmentCommand,
    &proxfusion::cli::kRecognizeCommand,   &proxfusion::cli::kShmCleanCommand,
};

const Command* find(const std::string& name) {
  for (const Command* command : kCommands) {
    if (name == command->name) return command;
  }
  return nullptr;
}

void help(std::ostream& out) {
  out << "usage: proxfusion COMMAND [ARGS]   (proxfusion COMMAND --help: its usage)\n\ncommands:\n";
  for (const Command* command : kCommands) out << "  " << command->name << "\t" << command->summary << "\n";
  out << "\nDDS commands take --domain N, --profile NAME (lan, loopback, local) and --profiles FILE.\n"
         "Exit codes: 0 done, 1 a file or peer failed (named in the message), 2 a wrong argument,\n"
         "3 nothing found (segment: no table, recognize: no instance).\n";
}

}  // namespace

int main(int argc, char** argv) {
  proxfusion::StopSignal stop_signal;
  proxfusion::log::set_program_name("proxfusion");
  const std::string name = argc < 2 ? "" : argv[1];
  if (name == "help" || name == "--help" || name == "-h") {
    if (argc == 3) {
      const Command* command = find(argv[2]);
      if (!command) {
        std::cerr << "proxfusion help: unknown command '" << argv[2] << "'\n";
        help(std::cerr);
        return 2;
      }
      std::cout << command->usage;
      return 0;
    }
    help(std::cout);
    return 0;
  }
  const Command* command = find(name);
  if (!command) {
    help(std::cerr);
    std::cerr << "proxfusion: " << (name.empty() ? "missing COMMAND" : "unknown command '" + name + "'") << "\n";
    return 2;
  }
  stop_signal.on_stop([] { std::_Exit(130); });  // commands are short-lived: Ctrl-C ends them now
  return proxfusion::cli::run_command(*command, proxfusion::cli::Args(argv + 2, argv + argc));
}
