#pragma once
// Synthetic finger proximity clouds for touch recognition tests and benchmarks: an object's true
// mesh ray-cast the way the fingers sense it (fingertip sensors coming down on its top, inner
// sensors looking horizontally at one or two of its sides; never its bottom), with Gaussian
// noise, the object standing at a random x, y and yaw on a random support height. Base frame, m.
#include <random>
#include <vector>

#include "proxfusion/common/geometry.h"
#include "proxfusion/mesh/ray_cast.h"

namespace proxfusion::perception::testing {

struct FingerCloudShape {
  int count = 100;            ///< points
  double top_fraction = 0.6;  ///< of the points from fingertips coming down at random x-y
  double noise_m = 0.002;     ///< Gaussian, per axis
  int sides = 0;              ///< sides the inner sensors see: 1 or 2; 0: either, at random
};

struct FingerCloud {
  std::vector<Vector3> points;                    ///< base frame
  Isometry3 X_BaseModel = Isometry3::Identity();  ///< where the object stands (the truth)
  double support_z = 0.0;                         ///< base z of the plane it stands on
};

/// `shape` is the object's mesh in its own frame (bottom centre, z up). The object stands at
/// x in [0.45, 0.75], y in [-0.2, 0.2], any yaw, on support_z in [0, 0.1]. Side rays come from a
/// random direction per side (spread +-17 deg, the second side at least 90 deg from the first),
/// at random heights and offsets across the object.
FingerCloud finger_cloud(const mesh::MeshBvh& shape, const FingerCloudShape& how, std::mt19937_64& rng);

}  // namespace proxfusion::perception::testing
