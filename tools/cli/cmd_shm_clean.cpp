// proxfusion shm-clean [--ports] [--dir DIR]
// Frees the shared memory that crashed or killed Fast DDS participants left in /dev/shm (see
// common/include/proxfusion/common/shm_cleanup.h). Segments of dead owners always; their
// ports only with --ports, which is for when no DDS participant of the system is running.
#include <sys/stat.h>

#include <iostream>
#include <stdexcept>

#include "cli.h"
#include "proxfusion/common/shm_cleanup.h"

namespace proxfusion::cli {

namespace {

constexpr const char* kUsage =
    "usage: proxfusion shm-clean [--ports] [--dir DIR]\n"
    "  frees the segments crashed Fast DDS participants left in DIR (/dev/shm); --ports also their ports,\n"
    "  only while no participant of the system runs\n";

int run_shm_clean(Args args) {
  const bool ports = take_flag(args, "--ports");
  const std::string dir = take_option(args, "--dir", "/dev/shm");
  expect_positional(args, 0, "");
  struct stat info {};
  if (::stat(dir.c_str(), &info) != 0 || !S_ISDIR(info.st_mode)) throw std::runtime_error(dir + ": not a directory");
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

}  // namespace

const Command kShmCleanCommand = {"shm-clean", "free the shared memory crashed DDS participants left in /dev/shm",
                                  kUsage, run_shm_clean};

}  // namespace proxfusion::cli
