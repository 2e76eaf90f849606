#pragma once
// Local 3-D features (paper §IV.B): keypoints by down-sampling, SHOT descriptors (Tombari et al.,
// the paper's [14]) computed with PCL. The implementation is in recognition.cpp (a PCL unit).
#include <vector>

#include "proxfusion/perception/cloud.h"

namespace proxfusion::perception {

/// SHOT352: 32 spatial bins x 11 normal-angle bins.
constexpr int kDescriptorSize = 352;

struct FeatureParams {
  double normal_radius_m = 0.008;     ///< surface normals from neighbours within this radius
  double descriptor_radius_m = 0.02;  ///< SHOT support (and local reference frame) radius
};

struct Features {
  Points keypoints;
  std::vector<float> descriptors;  ///< kDescriptorSize floats per keypoint; keypoints whose
                                   ///< descriptor could not be computed are left out
  size_t size() const { return keypoints.size(); }
};

/// Keypoints: one surface point per cube of `keypoint_spacing` (m) (PCL UniformSampling);
/// descriptors over the whole `surface`. Normals are turned towards `viewpoint`, where the
/// surface was seen from.
Features compute_features(const Points& surface, const Eigen::Vector3f& viewpoint, double keypoint_spacing,
                          const FeatureParams& params);

/// Sets PCL's console to errors only (its per-point warnings are expected with depth data).
void quiet_pcl();

}  // namespace proxfusion::perception
