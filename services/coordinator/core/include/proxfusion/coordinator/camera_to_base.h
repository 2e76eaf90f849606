#pragma once
// The calibration's map from the camera to the base frame: the corrected extrinsics and the camera
// scale fitted with them (calibration/README.md).
#include "proxfusion/common/geometry.h"

namespace proxfusion::coordinator {

/// Where a camera-frame point (camera optical frame, through the published intrinsics) lands in
/// the base frame under a calibration: X * diag(xy_scale, xy_scale, 1) * p. An isometry alone is
/// the paper's correction (scale 1).
struct CameraToBase {
  Isometry3 X = Isometry3::Identity();
  double xy_scale = 1.0;
  CameraToBase() = default;
  CameraToBase(const Isometry3& X_BaseCamera, double camera_xy_scale = 1.0)  // NOLINT: an isometry is one
      : X(X_BaseCamera), xy_scale(camera_xy_scale) {}
  Vector3 operator*(const Vector3& p_Camera) const {
    return X * Vector3(xy_scale * p_Camera.x(), xy_scale * p_Camera.y(), p_Camera.z());
  }
};

}  // namespace proxfusion::coordinator
