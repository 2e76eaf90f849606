// proxfusion shm-clean [--ports] [--dir DIR]
// Frees the shared memory that crashed or killed Fast DDS participants left in /dev/shm (see
// common/include/proxfusion/common/shm_cleanup.h). Segments of dead owners always; their
// ports only with --ports, which is for when no DDS participant of the system is running.
#include <iostream>

#include "cli.h"
#include "proxfusion/common/shm_cleanup.h"

namespace proxfusion::cli {

int run_shm_clean(Args args) {
  const bool ports = take_flag(args, "--ports");
  const std::string dir = take_option(args, "--dir", "/dev/shm");
  if (!args.empty()) {
    std::cerr << "usage: proxfusion shm-clean [--ports] [--dir DIR]\n";
    return 2;
  }
  const ShmCleanup result = clean_dead_fastdds_shm(ports, dir);
  std::cout << "segments: " << result.segments_removed << " of dead participants removed, " << result.segments_in_use
            << " in use\n";
  if (ports) {
    std::cout << "ports: " << result.ports_removed << " of dead participants removed, " << result.ports_in_use
              << " in use\n";
  }
  std::cout << "freed " << result.bytes_freed / (1024 * 1024) << " MiB\n";
  return 0;
}

}  // namespace proxfusion::cli
