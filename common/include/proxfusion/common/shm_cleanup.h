#pragma once
// Shared memory that Fast DDS left behind. A participant that dies without closing (SIGKILL, a
// crash, a container stopped hard) leaves its shared-memory segment (up to the profile's
// segment_size, 64 MiB, in /dev/shm) and its ports there; nothing frees them until the next boot.
// Each file has a lock file ("<name>_el") that its owner holds (flock) for as long as it lives,
// so a lock that can be taken means a dead owner.
//
// Segments of dead owners are safe to remove at any time: no live participant will be handed new
// data in them, and a mapping a live process still has stays valid after the name is gone.
// Ports are not: a live participant may still hold a dead peer's port open, and a restarted
// peer that takes the same port number must find the same port. Remove ports only when no
// participant of the system runs (the launcher does it before it starts the system). The same
// holds for data-sharing segments (a writer's pool of plain samples, a reader's notification
// segment), which have no lock file: they go with `ports` only. Even then, a port or data-sharing
// segment that a process this one can see (same PID namespace) has mapped is kept: so a test
// that cleans up after its own system does not pull a pool from under another test's live writer.
#include <cstddef>
#include <string>

namespace proxfusion {

struct ShmCleanup {
  size_t segments_removed = 0;
  size_t segments_in_use = 0;
  size_t ports_removed = 0;
  size_t ports_in_use = 0;
  size_t bytes_freed = 0;  ///< allocated size of the removed files
};

/// Removes the segments (and, with `ports`, the ports and every data-sharing segment) of dead Fast
/// DDS participants from `dir`.
/// Files it cannot inspect or remove (another user's) are left and counted as in use.
ShmCleanup clean_dead_fastdds_shm(bool ports, const std::string& dir = "/dev/shm");

}  // namespace proxfusion
