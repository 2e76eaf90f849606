#pragma once
// Replicas of one perception sharing one camera's frames (ReplicationSettings SHARED_STREAM):
// each frame goes to one replica, chosen from the frame's stamp alone, so that every replica
// decides alike without talking: replica `slot` of `count` (in rank order, the same list for
// all) processes the frames with frame_share(stamp, count) == slot. The stamp is mixed first
// (splitmix64), so the frames spread evenly whatever the camera's period.
#include <cstddef>
#include <cstdint>

#include "proxfusion/common/time.h"

namespace proxfusion::perception {

/// This replica's place among the replicas sharing the frames (count 1: alone).
struct ReplicaShare {
  size_t slot = 0;
  size_t count = 1;
};

inline size_t frame_share(StampNs stamp, size_t count) {
  if (count <= 1) return 0;
  uint64_t z = static_cast<uint64_t>(stamp) + 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return static_cast<size_t>(z % count);
}

}  // namespace proxfusion::perception
