#pragma once
// Where frames come from. Every source (the simulator's stream, a replayed folder, an OpenNI2
// device) sits behind this interface; camera_capture publishes whatever it delivers the same way.
#include <functional>
#include <memory>
#include <string>

#include "proxfusion/camera_capture/rgbd.h"

namespace proxfusion::camera_capture {

class FrameSource {
 public:
  struct Callbacks {
    /// A frame. May be called from the source's own thread (replay, device) or from the
    /// service's executor (sim); the receiver must not block it for long.
    std::function<void(SourceFrame&& frame)> on_frame;
    /// Input the source had to drop: `counter` names what (e.g. "malformed/rt/sim/camera/rgbd",
    /// "replay/bad_frame"), `reason` says why. Same threads as on_frame.
    std::function<void(const std::string& counter, const std::string& reason)> on_drop;
  };

  virtual ~FrameSource() = default;
  /// Starts delivering frames. Throws std::runtime_error when the source cannot start (no
  /// device, unreadable folder): a start-up error of the service.
  virtual void start(Callbacks callbacks) = 0;
  /// Stops delivering; no callback runs after it returns. Idempotent.
  virtual void stop() = 0;
  /// For logs: "sim rt/sim/camera/rgbd", "replay /data/rec (120 frames)", "openni2 <uri>".
  virtual std::string describe() const = 0;
};

}  // namespace proxfusion::camera_capture
