#pragma once
// Vision handle detection for mugs (paper §VI.B): the body is a vertical cylinder about the table
// normal through it; points farther from that axis than the body radius (plus a margin) are the
// handle. The axis is found by fitting a circle of the known radius to the object's points
// projected onto the table (RANSAC, then least squares), so the handle points are outliers of
// the fit.
#include <string>

#include "proxfusion/perception/cloud.h"
#include "proxfusion/perception/segmentation.h"

namespace proxfusion::perception {

struct HandleParams {
  double margin_m = 0.006;
  int min_points = 12;
  double body_band_m = 0.003;
  double rim_margin_m = 0.01;    ///< the top this deep is rim, not handle (a lip sticks out)
  double min_body_arc_deg = 90;  ///< the body's points must cover this much of its circle
  int ransac_iterations = 200;
};

struct HandleResult {
  bool axis_found = false;
  bool visible = false;
  std::string reason;                    ///< "not visible" or why the axis was not found
  Vector3 axis_point = Vector3::Zero();  ///< on the table plane, cloud frame
  Vector3 position = Vector3::Zero();    ///< mean of the handle points, cloud frame
  Vector3 direction = Vector3::Zero();   ///< unit, in the table plane, from the axis to the handle
  int points = 0;                        ///< handle points
  int nearby_points = 0;                 ///< of which from `nearby`
  int body_points = 0;                   ///< points within the band of the radius
};

/// `points` of one object in the cloud's frame; `table` in the same frame; `viewpoint` the sensor
/// (the body's centre lies beyond the visible surface from it). `nearby` points (other clusters
/// next to the object) may be handle points but take no part in finding the axis: when the part
/// of the handle that joins the body is hidden, the rest of it is a cluster of its own.
HandleResult detect_handle(const Points& points, const Points& nearby, const Plane& table, double body_radius,
                           const Vector3& viewpoint, const HandleParams& params);

/// Whether p is a handle point for a body of `body_radius` about the table normal through
/// `axis_point`: farther than the radius plus the margin, within three radii.
bool in_handle_ring(const Vector3& p, const Vector3& axis_point, const Vector3& normal, double body_radius,
                    const HandleParams& params);

/// Angle (rad) of `direction` about `axis`, from `reference` projected onto the plane normal to
/// `axis` (for a level table in the base frame: about +z from +x).
double angle_about(const Vector3& direction, const Vector3& axis, const Vector3& reference = Vector3::UnitX());

}  // namespace proxfusion::perception
