#include "proxfusion/perception/pipeline.h"

#include <algorithm>
#include <chrono>

namespace proxfusion::perception {

namespace {
double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}
}  // namespace

Pipeline::Pipeline(const PipelineParams& params, std::shared_ptr<const ModelLibrary> library)
    : params_(params), library_(std::move(library)), tracker_(params.tracking) {
  if (params_.recognition_enabled && library_)
    recognizer_ = std::make_unique<Recognizer>(library_, params_.recognition);
}

Pipeline::~Pipeline() = default;

FrameResult Pipeline::process(const Cloud& cloud, StampNs stamp, const Isometry3& X_OutCamera) {
  const auto start = std::chrono::steady_clock::now();
  FrameResult result;
  // Bad clouds: the caller counts them as malformed and carries on.
  if (cloud.size() == 0) {
    result.failure = "empty cloud";
    result.malformed = true;
    return result;
  }
  if (static_cast<size_t>(cloud.width) * cloud.height != cloud.size()) {
    result.failure = "width * height != number of points";
    result.malformed = true;
    return result;
  }
  const size_t finite = count_finite(cloud);
  if (finite < params_.min_finite_points) {
    result.failure = finite == 0 ? "no finite point" : "only " + std::to_string(finite) + " finite points";
    result.malformed = true;
    return result;
  }

  SegmentationParams segmentation = params_.segmentation;
  segmentation.viewpoint = Vector3::Zero();  // the sensor is the cloud's origin
  result.segmentation = segment(cloud, segmentation);
  result.timings.segmentation_ms = ms_since(start);
  if (!result.segmentation.plane_found) {
    result.failure = result.segmentation.failure;
    result.timings.total_ms = ms_since(start);
    return result;
  }
  const Table& table = result.segmentation.table;
  result.table_out = table.plane.transformed(X_OutCamera);
  result.table_centroid_out = X_OutCamera * table.centroid;

  // Recognition of each cluster, then tracking over frames.
  const auto recognition_start = std::chrono::steady_clock::now();
  std::vector<Points> object_points;
  std::vector<Observation> observations(result.segmentation.clusters.size());
  result.objects.resize(result.segmentation.clusters.size());
  // Which objects get recognition this frame (the budget, see PipelineParams).
  struct Candidate {
    size_t index;
    int priority;   // 0: no track yet, 1: track
    StampNs since;  // stamp of the last try
  };
  std::vector<Candidate> due;
  for (size_t i = 0; i < result.segmentation.clusters.size(); ++i) {
    ObjectResult& object = result.objects[i];
    object.indices = result.segmentation.clusters[i];
    object_points.push_back(gather(cloud, object.indices));
    object.centroid_camera = point_stats(object_points.back()).centroid;
    observations[i].centroid = object.centroid_camera;
    if (!recognizer_) continue;
    TrackInfo track;
    if (params_.max_recognitions_per_frame <= 0 || !tracker_.lookup(stamp, object.centroid_camera, &track)) {
      due.push_back(Candidate{i, 0, 0});
      continue;
    }
    const double period = track.labelled ? params_.recheck_period_s : params_.recheck_period_s / 5;
    if (stamp - track.last_attempt >= from_seconds(period)) due.push_back(Candidate{i, 1, track.last_attempt});
  }
  std::stable_sort(due.begin(), due.end(), [](const Candidate& a, const Candidate& b) {
    return a.priority != b.priority ? a.priority < b.priority : a.since < b.since;
  });
  if (params_.max_recognitions_per_frame > 0 && due.size() > static_cast<size_t>(params_.max_recognitions_per_frame)) {
    due.resize(static_cast<size_t>(params_.max_recognitions_per_frame));
  }
  for (const Candidate& candidate : due) {
    ObjectResult& object = result.objects[candidate.index];
    Observation& observation = observations[candidate.index];
    observation.attempted = true;
    ++result.timings.recognitions;
    const std::vector<Instance> instances =
        recognizer_->recognize_object(object_points[candidate.index], Eigen::Vector3f::Zero());
    if (!instances.empty()) {
      object.instance = instances.front();
      observation.recognized = true;
      observation.label = object.instance.label;
      observation.confidence = object.instance.confidence;
      observation.pose = object.instance.X_SceneModel;
    }
  }
  result.timings.recognition_ms = ms_since(recognition_start);
  const std::vector<TrackedObservation> tracked = tracker_.update(stamp, observations);

  for (size_t i = 0; i < result.objects.size(); ++i) {
    ObjectResult& object = result.objects[i];
    const TrackedObservation& track = tracked[i];
    object.track_id = track.track_id;
    object.label = track.label;
    object.confidence = track.confidence;
    object.recognized_this_frame = track.recognized_this_frame;
    object.model = library_ ? library_->find(track.label) : -1;
    const PointStats out_stats = point_stats(object_points[i], X_OutCamera);
    object.point_count = out_stats.count;
    object.centroid = out_stats.centroid;
    object.extent = out_stats.extent();
    object.box_center = 0.5 * (out_stats.min + out_stats.max);
    if (track.has_pose) {
      object.pose_camera = track.pose;
      object.pose = X_OutCamera * track.pose;
    } else {  // unknown: at the centroid, axes of the frame
      object.pose_camera = Isometry3::Identity();
      object.pose_camera.translation() = object.centroid_camera;
      object.pose = Isometry3::Identity();
      object.pose.translation() = object.centroid;
    }
  }

  // Vision handle detection. A piece of handle cut off from its body (the part joining them
  // hidden) is a small unknown cluster of its own next to the body: it counts as handle, and is
  // merged into the object when most of its points lie in the handle ring.
  std::vector<bool> merged(result.objects.size(), false);
  for (size_t i = 0; i < result.objects.size(); ++i) {
    ObjectResult& object = result.objects[i];
    if (merged[i] || object.model < 0 || !library_->models[static_cast<size_t>(object.model)].has_handle) continue;
    const double radius = library_->models[static_cast<size_t>(object.model)].body_radius;
    std::vector<size_t> fragments;
    Points nearby;
    for (size_t j = 0; j < result.objects.size(); ++j) {
      const ObjectResult& other = result.objects[j];
      if (j == i || merged[j] || other.model >= 0 || other.indices.size() >= object.indices.size()) continue;
      if ((other.centroid_camera - object.centroid_camera).norm() > 3 * radius) continue;
      fragments.push_back(j);
      nearby.insert(nearby.end(), object_points[j].begin(), object_points[j].end());
    }
    object.handle_checked = true;
    object.handle = detect_handle(object_points[i], nearby, table.plane, radius, Vector3::Zero(), params_.handle);
    if (object.handle.axis_found) {
      for (size_t j : fragments) {
        size_t in_ring = 0;
        for (const Eigen::Vector3f& p : object_points[j]) {
          in_ring +=
              in_handle_ring(p.cast<double>(), object.handle.axis_point, table.plane.normal, radius, params_.handle)
                  ? 1
                  : 0;
        }
        if (2 * in_ring < object_points[j].size()) continue;
        merged[j] = true;
        object.indices.insert(object.indices.end(), result.objects[j].indices.begin(), result.objects[j].indices.end());
        object_points[i].insert(object_points[i].end(), object_points[j].begin(), object_points[j].end());
      }
      const PointStats out_stats = point_stats(object_points[i], X_OutCamera);
      object.point_count = out_stats.count;
      object.centroid = out_stats.centroid;
      object.extent = out_stats.extent();
      object.box_center = 0.5 * (out_stats.min + out_stats.max);
      object.centroid_camera = point_stats(object_points[i]).centroid;
    }
    if (object.handle.visible) {
      object.handle_position = X_OutCamera * object.handle.position;
      object.handle_angle = angle_about(X_OutCamera.linear() * object.handle.direction, result.table_out.normal);
    }
  }
  if (std::find(merged.begin(), merged.end(), true) != merged.end()) {
    std::vector<ObjectResult> kept;
    for (size_t i = 0; i < result.objects.size(); ++i) {
      if (!merged[i]) kept.push_back(std::move(result.objects[i]));
    }
    result.objects = std::move(kept);
  }
  result.ok = true;
  result.timings.total_ms = ms_since(start);
  return result;
}

}  // namespace proxfusion::perception
