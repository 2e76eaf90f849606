#pragma once
// The Kinect-v1-like errors of the simulated depth camera, applied to an ideal render:
//  - lateral jitter: each pixel samples the surface ~0.8 px away from where it should;
//  - axial noise growing with distance, sigma(z) = a + b (z - z0)^2 (Nguyen et al. 2012);
//  - quantisation in disparity (baseline * f / z in 1/subpixel steps), so steps grow with z^2;
//  - dropouts in the projector's shadow behind depth edges and on grazing surfaces;
//  - the sensor's minimum and maximum range.
// Output: 16-bit depth in millimetres, 0 where there is no return. Deterministic per frame seed.
#include <cstdint>
#include <vector>

#include "proxfusion/robot_sim/renderer.h"
#include "scene.pb.h"

namespace proxfusion::sim {

class DepthNoiseModel {
 public:
  DepthNoiseModel(const pb::DepthNoise& config, const Intrinsics& intrinsics);

  /// Depth (mm) and colour of the frame, with noise; `frame_seed` picks this frame's noise.
  void apply(const RenderOutput& ideal, uint64_t frame_seed, std::vector<uint16_t>* depth_mm,
             std::vector<uint8_t>* rgb) const;
  /// Ideal depth to millimetres without any noise (for tests and noise-free renders).
  static void ideal_to_mm(const RenderOutput& ideal, std::vector<uint16_t>* depth_mm);

  /// Axial standard deviation at depth z (m).
  double axial_sigma(double z) const;
  /// Depth step of the disparity quantisation at depth z (m).
  double quantisation_step(double z) const;

 private:
  pb::DepthNoise config_;
  Intrinsics intrinsics_;
  std::vector<float> normal_table_;    // N(0, 1) samples, 4096
  std::vector<int8_t> lateral_table_;  // round(N(0, lateral_px)), 4096
};

}  // namespace proxfusion::sim
