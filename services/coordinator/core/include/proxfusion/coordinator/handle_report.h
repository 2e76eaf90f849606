#pragma once
// The outputs of Table II apart from the robot: the text table beside the paper's, the plot of
// true handle bearings against each method's, and the merged 360° cloud (Fig. 2 right): its
// figures against the cup's true mesh, a PCD file and a picture from above and from the side.
// Frames: base (z up); units m unless a name says otherwise.
#include <string>
#include <vector>

#include "proxfusion/common/geometry.h"
#include "report.pb.h"

namespace proxfusion::coordinator {

/// The camera's cup points (base, through the corrected extrinsics) and one scan's finger points.
struct MergedCloud {
  std::vector<Vector3> camera, left, right;
};

/// The cup as it truly stands (evaluation only).
struct CupGeometry {
  std::string mesh_path;  ///< OBJ, object frame = bottom centre, z up
  Isometry3 X_BaseCup = Isometry3::Identity();
  double body_radius = 0.044;  ///< m; farther from the axis (plus 3 mm) is the handle
  double height = 0.081;
};

/// Distances of the finger points and of the camera points (through the corrected extrinsics in
/// `cloud`, through the raw ones in `camera_raw`) to the true surface; finger points on the
/// handle. Throws std::runtime_error when the mesh cannot be read.
pb::MergedCloudFigures measure_merged_cloud(const MergedCloud& cloud, const std::vector<Vector3>& camera_raw,
                                            const CupGeometry& cup);

/// ASCII PCD, fields x y z rgb source (0 camera, 1 left finger, 2 right finger); camera grey,
/// left pink, right cyan. Throws std::runtime_error.
void write_merged_cloud_pcd(const MergedCloud& cloud, const std::string& path);

/// Two panels, from above and from the side (looking along base +y), centred on the cup's axis,
/// with the true mesh's outline. Throws std::runtime_error.
void draw_merged_cloud(const MergedCloud& cloud, const CupGeometry& cup, const std::string& path);

/// Table II as text, beside the paper's numbers.
std::string format_handle_table(const pb::HandleSearchReport& report);

/// True bearing (x) against each method's estimate (y) per trial, both in degrees; misses
/// along the bottom, wrong answers ringed. Throws std::runtime_error.
void draw_bearings(const pb::HandleSearchReport& report, const std::string& path);

}  // namespace proxfusion::coordinator
