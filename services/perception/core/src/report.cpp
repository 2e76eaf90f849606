#include "proxfusion/perception/report.h"

#include "perception.pb.h"

namespace proxfusion::perception {

namespace {
void set(pb::Vec3* out, const Vector3& v) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}
void set(pb::Quaternion* out, const Quaternion& q) {
  out->set_w(q.w());
  out->set_x(q.x());
  out->set_y(q.y());
  out->set_z(q.z());
}
}  // namespace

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
    set(plane->mutable_centroid(), s.table.centroid);
  }
  report->set_clusters_too_small(static_cast<uint32_t>(s.clusters_too_small));
  report->set_clusters_too_large(static_cast<uint32_t>(s.clusters_too_large));
  for (size_t i = 0; i < frame.objects.size(); ++i) {
    const ObjectResult& o = frame.objects[i];
    pb::ObjectReport* out = report->add_object();
    out->set_index(static_cast<uint32_t>(i));
    set(out->mutable_centroid(), o.centroid);
    out->set_point_count(static_cast<uint32_t>(o.point_count));
    set(out->mutable_extent(), o.extent);
    out->set_label(o.label);
    if (o.label != "unknown") {
      out->set_confidence(o.confidence);
      set(out->mutable_pose()->mutable_translation(), o.pose.translation());
      set(out->mutable_pose()->mutable_quaternion(), Quaternion(o.pose.linear()));
    }
    if (o.handle_checked) {
      pb::HandleReport* handle = out->mutable_handle();
      handle->set_visible(o.handle.visible);
      handle->set_points(static_cast<uint32_t>(o.handle.points));
      if (o.handle.visible) {
        set(handle->mutable_position(), o.handle_position);
        handle->set_angle_rad(o.handle_angle);
      }
    }
  }
  report->set_milliseconds(frame.timings.total_ms);
}

void fill_instance_report(const Instance& instance, pb::InstanceReport* report) {
  report->set_label(instance.label);
  set(report->mutable_translation(), instance.X_SceneModel.translation());
  set(report->mutable_rotation(), Quaternion(instance.X_SceneModel.linear()));
  report->set_correspondences(static_cast<uint32_t>(instance.correspondences));
  report->set_confidence(instance.confidence);
  report->set_mean_distance_m(instance.mean_distance);
  report->set_seen_fraction(instance.seen);
}

}  // namespace proxfusion::perception
