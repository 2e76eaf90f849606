// The service's configuration and the core's parameters have their defaults in two places: the
// schema (idl/proto/perception.proto) and the core structs. They must agree, so that a test or a
// command that builds the core with its defaults runs what the service runs with an empty config.
#include "proxfusion/perception/settings.h"

#include <gtest/gtest.h>

#include "perception.pb.h"

namespace proxfusion::perception {
namespace {

// Exact for integers and flags; doubles within 4 ulp (a default in degrees converts with rounding).
#define EXPECT_SAME_DEFAULT(field) EXPECT_EQ(from_schema.field, core.field) << #field
#define EXPECT_SAME_DEFAULT_DOUBLE(field) EXPECT_DOUBLE_EQ(from_schema.field, core.field) << #field

TEST(PerceptionConfig, CoreDefaultsAreTheSchemaDefaults) {
  const PipelineParams from_schema = pipeline_params(pb::PerceptionConfig());
  const PipelineParams core;
  EXPECT_SAME_DEFAULT_DOUBLE(segmentation.plane_distance_m);
  EXPECT_SAME_DEFAULT(segmentation.plane_max_iterations);
  EXPECT_SAME_DEFAULT(segmentation.plane_stride);
  EXPECT_SAME_DEFAULT(segmentation.min_plane_inliers);
  EXPECT_SAME_DEFAULT_DOUBLE(segmentation.table_connect_m);
  EXPECT_SAME_DEFAULT_DOUBLE(segmentation.min_height_m);
  EXPECT_SAME_DEFAULT_DOUBLE(segmentation.max_height_m);
  EXPECT_SAME_DEFAULT_DOUBLE(segmentation.cluster_tolerance_m);
  EXPECT_SAME_DEFAULT(segmentation.min_cluster_points);
  EXPECT_SAME_DEFAULT(segmentation.max_cluster_points);
  EXPECT_SAME_DEFAULT(recognition_enabled);
  EXPECT_SAME_DEFAULT(max_recognitions_per_frame);
  EXPECT_SAME_DEFAULT_DOUBLE(recheck_period_s);
  EXPECT_SAME_DEFAULT_DOUBLE(recognition.scene_keypoint_spacing_m);
  EXPECT_SAME_DEFAULT(recognition.scene_keypoint_divisions);
  EXPECT_SAME_DEFAULT(recognition.max_feature_points);
  EXPECT_SAME_DEFAULT_DOUBLE(recognition.max_descriptor_distance);
  EXPECT_SAME_DEFAULT(recognition.matches_per_model);
  EXPECT_SAME_DEFAULT_DOUBLE(recognition.consensus_size_m);
  EXPECT_SAME_DEFAULT(recognition.min_correspondences);
  EXPECT_SAME_DEFAULT(recognition.max_hypotheses_per_model);
  EXPECT_SAME_DEFAULT(recognition.max_refined_hypotheses);
  EXPECT_SAME_DEFAULT(recognition.icp_iterations);
  EXPECT_SAME_DEFAULT_DOUBLE(recognition.icp_max_distance_m);
  EXPECT_SAME_DEFAULT_DOUBLE(recognition.inlier_distance_m);
  EXPECT_SAME_DEFAULT_DOUBLE(recognition.min_confidence);
  EXPECT_SAME_DEFAULT_DOUBLE(recognition.descriptor_eps);
  EXPECT_SAME_DEFAULT_DOUBLE(recognition.accept_confidence);
  EXPECT_SAME_DEFAULT_DOUBLE(recognition.min_scene_confidence);
  EXPECT_SAME_DEFAULT_DOUBLE(tracking.gate_m);
  EXPECT_SAME_DEFAULT_DOUBLE(tracking.track_timeout_s);
  EXPECT_SAME_DEFAULT_DOUBLE(tracking.label_hold_s);
  EXPECT_SAME_DEFAULT_DOUBLE(handle.margin_m);
  EXPECT_SAME_DEFAULT(handle.min_points);
  EXPECT_SAME_DEFAULT_DOUBLE(handle.body_band_m);
  EXPECT_SAME_DEFAULT_DOUBLE(handle.rim_margin_m);
  EXPECT_SAME_DEFAULT_DOUBLE(handle.min_body_arc_deg);
  EXPECT_SAME_DEFAULT(min_finite_points);
}

}  // namespace
}  // namespace proxfusion::perception
