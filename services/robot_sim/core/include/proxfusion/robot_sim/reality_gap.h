#pragma once
// The reality gap (scene.proto's RealityGap): the errors of a real camera, arm and hand that the
// ideal simulator leaves out, drawn once per seed from the scene's magnitudes and then applied
// deterministically. Each source is off unless its block is in the scene.
//  - CameraTruth: the true camera behind the published camera_info: intrinsics error, radial
//    distortion, colour-to-depth misregistration, a systematic depth error growing with range,
//    a static depth pattern, flying pixels at depth edges.
//  - ArmTruth: the true tool pose and gripper opening behind what the arm reports.
//  - FingerTruth: drift of the base values, cross-talk, another incidence law.
// Frames: the camera's optical frame (z forward, x right, y down), pixels (u right, v down);
// the arm's base frame. Units: m, px, rad unless a name says otherwise.
#include <cstdint>
#include <vector>

#include "proxfusion/common/geometry.h"
#include "proxfusion/mesh/depth_render.h"
#include "scene.pb.h"

namespace proxfusion::sim {

// scene.h includes this header for World; renderer.h includes scene.h.
using Intrinsics = mesh::PinholeCamera;
struct RenderOutput;

struct CameraTruth {
  bool enabled = false;
  Intrinsics published;     ///< what camera_info says (the scene's intrinsics, D = 0)
  Intrinsics true_pinhole;  ///< the true camera's pinhole part
  double k1 = 0, k2 = 0, k3 = 0;
  /// The depth image's displacement against the colour image (px): depth pixel (u, v) shows what
  /// the registered colour pixel (u + du, v + dv) would.
  double registration_du = 0, registration_dv = 0;
  double depth_quadratic = 0;  ///< z_measured = z + q z^2 (1/m)
  double pattern_sigma_1m = 0;
  double pattern_cell_px = 12;
  std::vector<float> pattern;  ///< N(0, 1) at cell corners, (cells_u + 1) x (cells_v + 1)
  int pattern_cells_u = 0, pattern_cells_v = 0;
  double flying_pixel_fraction = 0;
  double edge_jump = 0.02;  ///< depth_noise.edge_jump: what counts as a depth edge (m)

  /// Draws the camera of `seed`; disabled (all zero) without the scene's block.
  static CameraTruth draw(const pb::CameraErrors* config, const Intrinsics& published, double edge_jump, uint32_t seed);

  /// Brown's radial factor 1 + k1 r^2 + k2 r^4 + k3 r^6 at r^2 (normalised coordinates).
  double radial_factor(double r2) const { return 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3)); }
  /// Where the true camera images the ray through normalised (x, y): distorted pixel.
  Eigen::Vector2d project_normalised(double x, double y) const;
  /// The normalised undistorted ray the true camera's pixel (u, v) sees (fixed-point inverse).
  Eigen::Vector2d undistort_pixel(double u, double v) const;
  /// The static depth pattern at pixel (u, v): N(0, 1) at every pixel, smooth (bilinear between
  /// cell corners, rescaled to unit variance).
  double pattern_at(double u, double v) const;
  /// The measured depth of a surface at true depth z seen at pixel (u, v) (no per-frame noise).
  double biased_depth(double z, double u, double v) const {
    return z + depth_quadratic * z * z + pattern_sigma_1m * z * z * pattern_at(u, v);
  }

  /// Turns an ideal pinhole render through `true_pinhole` into what the true camera delivers:
  /// the lens's distortion, the depth channel's misregistration, its systematic and static
  /// errors, and flying pixels (per frame, from `frame_seed`). Colour is resampled bilinearly,
  /// depth, ids and incidence by the nearest pixel (depth is not blended across edges except by
  /// the flying pixels).
  void apply(const RenderOutput& pinhole, uint64_t frame_seed, RenderOutput* out) const;

 private:
  // Per output pixel, where to sample the pinhole render: colour (x, y) and depth (x, y), px.
  mutable std::vector<float> color_map_, depth_map_;
  void build_maps(int width, int height) const;
};

struct ArmTruth {
  bool enabled = false;
  Vector3 offset = Vector3::Zero();                    ///< m, base frame
  Eigen::Matrix3d gradient = Eigen::Matrix3d::Zero();  ///< m per m
  Vector3 reference = Vector3(0.58, 0.0, 0.0);         ///< m, base frame
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  double width_offset = 0, width_scale = 0;

  static ArmTruth draw(const pb::ArmErrors* config, uint32_t seed);

  /// The true tool pose when the arm reports (or is commanded to) `reported`.
  Isometry3 true_pose(const Isometry3& reported) const;
  /// What the arm reports when the tool truly is at `truth` (the inverse of true_pose).
  Isometry3 reported_pose(const Isometry3& truth) const;
  /// The tool centre's reported position when it truly is at `truth` (base frame, m): the
  /// position part of reported_pose, which the tool's rotation does not change.
  Vector3 reported_position(const Vector3& truth) const;
  /// A point in the arm's own frame: where the arm reports a point of the hand `lever` from the
  /// tool centre (base axes, as the arm reports its orientation; the fingertips of a tool
  /// pointing down: (0, 0, -finger_length)) when that point truly is at `truth`. The rotation
  /// error turns the lever, so it moves points away from the tool centre. This is what touch
  /// measures, and what a robot acting on vision must hit.
  Vector3 reported_point(const Vector3& truth, const Vector3& lever) const;
  double true_width(double reported) const { return (reported - width_offset) / (1.0 + width_scale); }
  double reported_width(double truth) const { return truth * (1.0 + width_scale) + width_offset; }
};

struct FingerTruth {
  bool enabled = false;
  std::vector<double> drift_per_s;  ///< per sensor, counts per second of simulated time
  double cross_talk = 0;
  double incidence_exponent = 1.0;

  static FingerTruth draw(const pb::FingerErrors* config, int sensors, uint32_t seed);
};

}  // namespace proxfusion::sim
