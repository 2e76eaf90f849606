#include "proxfusion/perception/report.h"

#include "perception.pb.h"
#include "proxfusion/common/proto_geometry.h"

namespace proxfusion::perception {

void fill_segment_report(const FrameResult& frame, pb::SegmentReport* report) {
  const SegmentationResult& s = frame.segmentation;
  report->set_finite_points(s.finite_points);
  report->set_plane_found(s.plane_found);
  if (!frame.failure.empty()) report->set_failure(frame.failure);
  if (s.plane_found) {
    pb::PlaneReport* plane = report->mutable_plane();
    plane->add_coefficients(s.table.plane.normal.x());
    plane->add_coefficients(s.table.plane.normal.y());
    plane->add_coefficients(s.table.plane.normal.z());
    plane->add_coefficients(s.table.plane.offset);
    plane->set_inlier_count(s.table.inlier_count);
    to_proto(s.table.centroid, plane->mutable_centroid());
  }
  report->set_clusters_too_small(static_cast<uint32_t>(s.clusters_too_small));
  report->set_clusters_too_large(static_cast<uint32_t>(s.clusters_too_large));
  for (size_t i = 0; i < frame.objects.size(); ++i) {
    const ObjectResult& o = frame.objects[i];
    pb::ObjectReport* out = report->add_object();
    out->set_index(static_cast<uint32_t>(i));
    to_proto(o.centroid, out->mutable_centroid());
    out->set_point_count(static_cast<uint32_t>(o.point_count));
    to_proto(o.extent, out->mutable_extent());
    out->set_label(o.label);
    if (o.label != "unknown") {
      out->set_confidence(o.confidence);
      to_proto(o.pose, out->mutable_pose());
    }
    if (o.handle_checked) {
      pb::HandleReport* handle = out->mutable_handle();
      handle->set_visible(o.handle.visible);
      handle->set_points(static_cast<uint32_t>(o.handle.points));
      if (o.handle.visible) {
        to_proto(o.handle_position, handle->mutable_position());
        handle->set_angle_rad(o.handle_angle);
      }
    }
  }
  report->set_milliseconds(frame.timings.total_ms);
}

void fill_instance_report(const Instance& instance, pb::InstanceReport* report) {
  report->set_label(instance.label);
  pose_to_proto(instance.X_SceneModel, report);
  report->set_correspondences(static_cast<uint32_t>(instance.correspondences));
  report->set_confidence(instance.confidence);
  report->set_mean_distance_m(instance.mean_distance);
  report->set_seen_fraction(instance.seen);
}

}  // namespace proxfusion::perception
