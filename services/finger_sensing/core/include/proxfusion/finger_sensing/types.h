#pragma once
// Plain types shared by the finger_sensing core: one raw frame of the 16 sensors as a link
// (simulator or serial board) delivers it. No DDS, no IDL types.
#include <array>
#include <cstdint>

#include "proxfusion/common/time.h"
#include "proxfusion/robot/gripper_model.h"

namespace proxfusion::finger_sensing {

constexpr int kSensors = robot::kSensorCount;
/// The sensors are 16-bit: a count above this is not a reading.
constexpr uint32_t kMaxCount = 65535;

using Counts = std::array<uint32_t, kSensors>;

/// One frame of the board: 16 counts taken in the same 10 ms loop.
struct RawSample {
  StampNs stamp = 0;      ///< sample time (simulated time from the simulator, host clock from a serial board)
  uint32_t sequence = 0;  ///< the board's frame counter
  Counts counts{};
};

}  // namespace proxfusion::finger_sensing
