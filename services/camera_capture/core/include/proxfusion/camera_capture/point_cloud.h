#pragma once
// Depth + colour -> organized XYZRGB points (the maths of rt/<camera>/points, without DDS).
#include <cstdint>
#include <cstring>

#include "proxfusion/camera_capture/rgbd.h"
#include "proxfusion/common/back_projection.h"

namespace proxfusion::camera_capture {

using proxfusion::pack_rgb;

/// The organized XYZRGB points of a frame (proxfusion::back_project_xyzrgb over its images):
/// width x height points of kPointStep bytes to `out`, which must hold that many; NaN where depth
/// is 0. Returns the number of points with depth. Preconditions: validate(images, intrinsics) is
/// empty.
size_t depth_to_xyzrgb(const RgbdImage& images, const Intrinsics& intrinsics, uint8_t* out);

}  // namespace proxfusion::camera_capture
