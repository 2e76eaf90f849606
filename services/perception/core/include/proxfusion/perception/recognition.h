#pragma once
// Object recognition (paper §IV.B): SHOT correspondences between scene and model keypoints,
// grouped by geometric consistency into instances with a 6-D pose, refined by ICP (scene points
// onto the model surface) and verified: confidence = (fraction of the object's points the posed
// model explains) x (fraction of the posed model's visible points the scene has). PCL stays in
// recognition.cpp.
#include <memory>
#include <string>
#include <vector>

#include "proxfusion/perception/model_library.h"

namespace proxfusion::perception {

struct RecognitionParams {
  double scene_keypoint_spacing_m = 0.004;  ///< least keypoint spacing on an object (m)
  int scene_keypoint_divisions = 12;        ///< spacing = max(least, object diameter / this)
  int max_feature_points = 4000;            ///< larger objects are thinned before normals and SHOT
  double max_descriptor_distance = 0.25;    ///< squared SHOT distance
  int matches_per_model = 3;                ///< correspondences per scene keypoint and model
  double consensus_size_m = 0.008;
  int min_correspondences = 4;
  int max_hypotheses_per_model = 4;
  int max_refined_hypotheses = 3;  ///< over all models, best first look first
  int icp_iterations = 25;
  double icp_max_distance_m = 0.01;
  double inlier_distance_m = 0.005;
  double min_confidence = 0.3;        ///< recognize_object: explained x seen
  double accept_confidence = 0.8;     ///< a hypothesis this good ends the search
  double min_scene_confidence = 0.5;  ///< find_instances: seen x (1 - mean distance / inlier distance)
  double descriptor_eps = 4.0;        ///< approximate kd search: branches pruned (1 + eps) early
};

struct Instance {
  int model = -1;
  std::string label;
  Isometry3 X_SceneModel = Isometry3::Identity();
  int correspondences = 0;     ///< in the group the pose came from
  double explained = 0.0;      ///< fraction of the object's points within inlier distance of the model
  double seen = 0.0;           ///< fraction of visible model points with a scene point within inlier distance
  double mean_distance = 0.0;  ///< visible model points to their nearest scene point (m)
  double confidence = 0.0;
};

struct RecognitionStats {
  int scene_keypoints = 0;
  int correspondences = 0;  ///< before grouping, over every model
  int hypotheses = 0;       ///< groups refined and verified
  // Where the time went (ms).
  double features_ms = 0, match_ms = 0, group_ms = 0, refine_ms = 0, verify_ms = 0;
};

class Recognizer {
 public:
  /// Prepares search structures for every model (descriptor trees, surface trees).
  Recognizer(std::shared_ptr<const ModelLibrary> library, const RecognitionParams& params);
  ~Recognizer();
  Recognizer(const Recognizer&) = delete;
  Recognizer& operator=(const Recognizer&) = delete;

  /// Verified hypotheses (confidence >= min_confidence), best first, for one object's points (a
  /// cluster, table removed) seen from `viewpoint` (the sensor, in the object's frame).
  std::vector<Instance> recognize_object(const Points& object, const Eigen::Vector3f& viewpoint,
                                         RecognitionStats* stats = nullptr) const;
  /// Instances of every model in a whole scene (clutter and table included), verified against the
  /// scene around each, keypoints scene_keypoint_spacing_m apart; confidence = seen fraction x
  /// (1 - mean distance / inlier distance), at least min_scene_confidence ("explained" means
  /// nothing in clutter). Overlapping instances of one model are merged.
  std::vector<Instance> find_instances(const Points& scene, const Eigen::Vector3f& viewpoint,
                                       RecognitionStats* stats = nullptr) const;

  const ModelLibrary& library() const { return *library_; }
  const RecognitionParams& params() const { return params_; }

 private:
  struct Impl;
  std::shared_ptr<const ModelLibrary> library_;
  RecognitionParams params_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace proxfusion::perception
