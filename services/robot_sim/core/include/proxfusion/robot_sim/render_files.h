#pragma once
// One simulated frame as files, so renders can be checked offline and replayed by
// camera_capture's replay source:
//   color.png         8-bit RGB
//   depth.png         16-bit depth in millimetres, 0 = no return
//   camera_info.json  proxfusion.pb.CameraIntrinsics in Protobuf's JSON mapping
//   ground_truth.json proxfusion.pb.RenderGroundTruth: true camera pose, wrist and tag poses,
//                     object poses and centroids (base frame, metres and quaternions)
#include <string>

#include "proxfusion/robot_sim/simulation.h"

namespace proxfusion::sim {

struct RenderFilesOptions {
  bool noise = true;        ///< apply the camera's depth and colour noise
  uint64_t frame_seed = 1;  ///< which noise
};

/// Renders the simulation's current state and writes the four files into `folder` (created if
/// needed). Throws std::runtime_error when a file cannot be written.
void write_render_files(Simulation& sim, const std::string& folder, const RenderFilesOptions& options);

}  // namespace proxfusion::sim
