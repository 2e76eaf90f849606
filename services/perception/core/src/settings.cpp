#include "proxfusion/perception/settings.h"

#include "perception.pb.h"

namespace proxfusion::perception {

PipelineParams pipeline_params(const pb::PerceptionConfig& config) {
  PipelineParams p;
  const pb::SegmentationSettings& s = config.segmentation();
  p.segmentation.plane_distance_m = s.plane_distance_m();
  p.segmentation.plane_max_iterations = static_cast<int>(s.plane_max_iterations());
  p.segmentation.plane_stride = static_cast<int>(s.plane_stride());
  p.segmentation.min_plane_inliers = static_cast<int>(s.min_plane_inliers());
  p.segmentation.table_connect_m = s.table_connect_m();
  p.segmentation.min_height_m = s.min_height_m();
  p.segmentation.max_height_m = s.max_height_m();
  p.segmentation.cluster_tolerance_m = s.cluster_tolerance_m();
  p.segmentation.min_cluster_points = static_cast<int>(s.min_cluster_points());
  p.segmentation.max_cluster_points = static_cast<int>(s.max_cluster_points());
  const pb::RecognitionSettings& r = config.recognition();
  p.recognition_enabled = r.enabled();
  p.max_recognitions_per_frame = static_cast<int>(r.max_per_frame());
  p.recheck_period_s = r.recheck_period_s();
  p.recognize_in_background = r.in_background();
  p.background_nice = r.background_nice();
  p.recognition.scene_keypoint_spacing_m = r.scene_keypoint_spacing_m();
  p.recognition.scene_keypoint_divisions = static_cast<int>(r.scene_keypoint_divisions());
  p.recognition.max_feature_points = static_cast<int>(r.max_feature_points());
  p.recognition.max_descriptor_distance = r.max_descriptor_distance();
  p.recognition.matches_per_model = static_cast<int>(r.matches_per_model());
  p.recognition.consensus_size_m = r.consensus_size_m();
  p.recognition.min_correspondences = static_cast<int>(r.min_correspondences());
  p.recognition.max_hypotheses_per_model = static_cast<int>(r.max_hypotheses_per_model());
  p.recognition.max_refined_hypotheses = static_cast<int>(r.max_refined_hypotheses());
  p.recognition.icp_iterations = static_cast<int>(r.icp_iterations());
  p.recognition.icp_max_distance_m = r.icp_max_distance_m();
  p.recognition.inlier_distance_m = r.inlier_distance_m();
  p.recognition.min_confidence = r.min_confidence();
  p.recognition.descriptor_eps = r.descriptor_eps();
  p.recognition.accept_confidence = r.accept_confidence();
  p.recognition.min_scene_confidence = r.min_scene_confidence();
  const pb::TrackingSettings& t = config.tracking();
  p.tracking.gate_m = t.gate_m();
  p.tracking.track_timeout_s = t.track_timeout_s();
  p.tracking.label_hold_s = t.label_hold_s();
  const pb::HandleSettings& h = config.handle();
  p.handle.margin_m = h.margin_m();
  p.handle.min_points = static_cast<int>(h.min_points());
  p.handle.body_band_m = h.body_band_m();
  p.handle.rim_margin_m = h.rim_margin_m();
  p.handle.min_body_arc_deg = h.min_body_arc_deg();
  p.min_finite_points = config.min_finite_points();
  return p;
}

}  // namespace proxfusion::perception
