// proxfusion: the command line of the system. `proxfusion help` lists the commands.
#include <iostream>
#include <string>

#include "cli.h"
#include "proxfusion/common/log.h"
#include "proxfusion/common/stop_signal.h"

namespace {

struct Command {
  const char* name;
  const char* summary;
  int (*run)(proxfusion::cli::Args);
};

const Command kCommands[] = {
    {"topics", "list the topics seen on the DDS domain, with their types", proxfusion::cli::run_topics},
    {"echo", "print the samples of a topic as text", proxfusion::cli::run_echo},
    {"detect-tags", "detect AprilTags in an image file (ids, corners, margin, pose with intrinsics)",
     proxfusion::cli::run_detect_tags},
    {"arm", "move the tool to X,Y,Z,YAW (base frame) and wait for the arm", proxfusion::cli::run_arm},
    {"health", "check a service's heartbeat (exit 0 when OK or WARN)", proxfusion::cli::run_health},
    {"sim-finger-samples", "simulated finger readings at known distances, for finger-calibrate",
     proxfusion::cli::run_sim_finger_samples},
    {"sim-render", "render one simulated RGB-D frame of a scene to files", proxfusion::cli::run_sim_render},
    {"finger-calibrate", "fit the finger sensors' Equation 1 constants from distance/count samples",
     proxfusion::cli::run_finger_calibrate},
    {"build-models", "build perception's model library from its recipe", proxfusion::cli::run_build_models},
    {"segment", "table plane and objects of a PCD cloud (perception's pipeline)", proxfusion::cli::run_segment},
    {"recognize", "instances of a PCD model in a PCD scene, with their poses", proxfusion::cli::run_recognize},
    {"shm-clean", "free the shared memory crashed DDS participants left in /dev/shm", proxfusion::cli::run_shm_clean},
};

int help() {
  std::cout << "usage: proxfusion COMMAND [ARGS]\n\ncommands:\n";
  for (const Command& command : kCommands) std::cout << "  " << command.name << "\t" << command.summary << "\n";
  std::cout << "\nDDS commands take --domain N, --profile NAME (lan, loopback) and --profiles FILE.\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  proxfusion::StopSignal stop_signal;
  proxfusion::log::set_program_name("proxfusion");
  if (argc < 2 || std::string(argv[1]) == "help" || std::string(argv[1]) == "--help") return help();
  const std::string name = argv[1];
  proxfusion::cli::Args args(argv + 2, argv + argc);
  for (const Command& command : kCommands) {
    if (name != command.name) continue;
    stop_signal.on_stop([] { std::_Exit(130); });  // commands are short-lived: Ctrl-C ends them now
    try {
      return command.run(args);
    } catch (const std::exception& error) {
      std::cerr << "proxfusion " << name << ": " << error.what() << "\n";
      return 1;
    }
  }
  std::cerr << "proxfusion: unknown command '" << name << "' (try: proxfusion help)\n";
  return 2;
}
