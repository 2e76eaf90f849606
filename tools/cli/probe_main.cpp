// proxfusion-probe: the two commands containers run every few seconds, `health` and `shm-clean`
// (the same code as `proxfusion health` / `proxfusion shm-clean`), in an executable that links
// only DDS and the message types. `proxfusion` itself loads some 200 shared libraries (PCL, VTK,
// OpenCV, ...): 10-20 s per start inside a container on a loaded two-core machine with
// fuse-overlayfs, longer than a health check may take.
//   proxfusion-probe health SERVICE [--instance NAME] [--timeout S] [--max-age S] [DDS options]
//   proxfusion-probe shm-clean [--ports]
//   proxfusion-probe monitor --dir DIR [DDS options]   (keeps the heartbeats in files for health)
#include <algorithm>
#include <iostream>
#include <string>

#include "cli.h"
#include "proxfusion/common/log.h"
#include "proxfusion/common/stop_signal.h"

int main(int argc, char** argv) {
  proxfusion::StopSignal stop_signal;
  proxfusion::log::set_program_name("proxfusion-probe");
  const std::string name = argc >= 2 ? argv[1] : "";
  proxfusion::cli::Args args(argv + std::min(argc, 2), argv + argc);
  stop_signal.on_stop([] { std::_Exit(130); });
  try {
    if (name == "health") return proxfusion::cli::run_command(proxfusion::cli::kHealthCommand, args);
    if (name == "shm-clean") return proxfusion::cli::run_command(proxfusion::cli::kShmCleanCommand, args);
    if (name == "monitor") return proxfusion::cli::run_health_monitor(args);
  } catch (const std::exception& error) {
    std::cerr << "proxfusion-probe " << name << ": " << error.what() << "\n";
    return 1;
  }
  std::cerr << "usage: proxfusion-probe health SERVICE [options] | shm-clean [--ports] | monitor --dir DIR\n";
  return 2;
}
