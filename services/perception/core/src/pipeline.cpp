#include "proxfusion/perception/pipeline.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

namespace proxfusion::perception {

namespace {
// A background recheck holds its object's label this long at most (real time): a thread that
// stopped must not keep stale labels alive (at 30 Hz with a few objects a batch takes 10-60 ms).
constexpr std::chrono::seconds kOutstandingRecheckHoldsLabel{10};

double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}
}  // namespace

// Recognition on a thread of its own, one batch at a time. process() hands over the due labelled
// objects' points (copies: the frame's cloud is not kept) when the thread is idle, and gives the
// results of a finished batch to the next frame it processes. The thread only calls the recognizer's
// const recognize_object(); it runs at a higher nice value, so that on busy cores the frames go
// first.
class Pipeline::BackgroundRecognition {
 public:
  using SteadyTime = std::chrono::steady_clock::time_point;
  struct Job {
    Vector3 centroid_camera;  ///< the object's, in the frame it was handed over with
    Points points;
  };
  struct Done {
    Vector3 centroid_camera;
    std::vector<Instance> instances;  ///< best first; empty: not recognised
    bool failed = false;              ///< recognize_object threw (counted by the caller)
  };

  BackgroundRecognition(const Recognizer& recognizer, int nice)
      : recognizer_(recognizer), thread_([this, nice] { run(nice); }) {}
  ~BackgroundRecognition() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();  // after the batch in hand, if any
  }

  bool busy() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return running_ || !jobs_.empty();
  }
  /// False while the last batch is still being recognised: the objects stay due, for a later frame.
  bool submit(std::vector<Job> jobs) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (running_ || !jobs_.empty()) return false;
      const SteadyTime now = std::chrono::steady_clock::now();
      for (const Job& job : jobs) outstanding_.push_back({job.centroid_camera, now});
      jobs_ = std::move(jobs);
    }
    wake_.notify_one();
    return true;
  }
  std::vector<Done> take_results() {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const Done& done : done_) {
      const auto it = std::find_if(outstanding_.begin(), outstanding_.end(),
                                   [&](const Outstanding& o) { return o.centroid_camera == done.centroid_camera; });
      if (it != outstanding_.end()) outstanding_.erase(it);
    }
    return std::exchange(done_, {});
  }
  /// Centroids (camera frame, at hand-over) of the jobs handed over whose results have not been
  /// taken yet, and handed over after `since` (real time: the thread runs in real time, whatever
  /// the stamps do).
  std::vector<Vector3> outstanding_since(SteadyTime since) const {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<Vector3> centroids;
    for (const Outstanding& o : outstanding_) {
      if (o.handed_at >= since) centroids.push_back(o.centroid_camera);
    }
    return centroids;
  }
  /// Tests: while held, the thread starts no batch (a batch handed over waits, and busy() holds).
  void hold(bool held) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      held_ = held;
    }
    wake_.notify_all();
  }

 private:
  struct Outstanding {
    Vector3 centroid_camera;
    SteadyTime handed_at;
  };

  void run(int nice) {
    // Linux: setpriority() on a thread id sets that thread's nice value only. When it is refused,
    // the thread runs at the process's priority: slower frames on busy cores, nothing worse.
    setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), nice);
    for (;;) {
      std::vector<Job> jobs;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [this] { return stop_ || (!held_ && !jobs_.empty()); });
        if (stop_) return;
        jobs = std::move(jobs_);
        jobs_.clear();
        running_ = true;
      }
      std::vector<Done> done;
      for (const Job& job : jobs) {
        Done result{job.centroid_camera, {}, false};
        try {
          result.instances = recognizer_.recognize_object(job.points, Eigen::Vector3f::Zero());
        } catch (const std::exception&) {
          result.failed = true;  // the object keeps what its track holds until its next recheck
        }
        done.push_back(std::move(result));
      }
      std::lock_guard<std::mutex> lock(mutex_);
      done_.insert(done_.end(), std::make_move_iterator(done.begin()), std::make_move_iterator(done.end()));
      running_ = false;
    }
  }

  const Recognizer& recognizer_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::vector<Job> jobs_;
  std::vector<Done> done_;
  std::vector<Outstanding> outstanding_;  ///< handed over, results not taken yet
  bool running_ = false;
  bool held_ = false;
  bool stop_ = false;
  std::thread thread_;  // last: it starts once the rest is built
};

Pipeline::Pipeline(const PipelineParams& params, std::shared_ptr<const ModelLibrary> library)
    : params_(params), library_(std::move(library)), tracker_(params.tracking) {
  if (params_.recognition_enabled && library_)
    recognizer_ = std::make_unique<Recognizer>(library_, params_.recognition);
  if (recognizer_ && params_.recognize_in_background) {
    background_ = std::make_unique<BackgroundRecognition>(*recognizer_, params_.background_nice);
  }
}

Pipeline::~Pipeline() = default;  // background_ (declared last) stops before the recognizer goes

bool Pipeline::background_busy() const { return background_ && background_->busy(); }

void Pipeline::hold_background_for_test(bool held) {
  if (background_) background_->hold(held);
}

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
  }
  // Background results: each to this frame's object nearest the centroid it was recognised at,
  // within the tracker's gate (an object that moved further, or went, loses it: it is tried again
  // when next due). The pose moves with the centroid since.
  if (background_) {
    for (BackgroundRecognition::Done& done : background_->take_results()) {
      if (done.failed) ++result.timings.background_errors;
      if (done.instances.empty()) continue;
      int nearest = -1;
      double nearest_distance = params_.tracking.gate_m;
      for (size_t i = 0; i < observations.size(); ++i) {
        const double d = (observations[i].centroid - done.centroid_camera).norm();
        if (!observations[i].recognized && d <= nearest_distance) {
          nearest = static_cast<int>(i);
          nearest_distance = d;
        }
      }
      if (nearest < 0) continue;
      Instance& instance = done.instances.front();
      instance.X_SceneModel.translation() += observations[static_cast<size_t>(nearest)].centroid - done.centroid_camera;
      ObjectResult& object = result.objects[static_cast<size_t>(nearest)];
      Observation& observation = observations[static_cast<size_t>(nearest)];
      object.instance = instance;
      observation.recognized = true;
      observation.label = instance.label;
      observation.confidence = instance.confidence;
      observation.pose = instance.X_SceneModel;
      ++result.timings.background_results;
    }
  }
  // An object whose recheck is still running keeps its label, however old, until the result
  // comes: in the simulator's FAST mode the stamps run faster than the thread, and a hold on stamps
  // alone would drop labels that are being confirmed. Not for ever: a recheck handed over more than
  // kOutstandingRecheckHoldsLabel ago (real time) no longer holds it.
  std::vector<Vector3> outstanding;
  if (background_) {
    outstanding = background_->outstanding_since(std::chrono::steady_clock::now() - kOutstandingRecheckHoldsLabel);
  }
  // What is due: labelled objects (rechecks) and the rest, each by its own budget when the
  // rechecks go to the background. With one list, rechecks waiting for a busy thread (their last
  // try the oldest) took the whole budget every frame and the unlabelled objects were never tried
  // again: the likely cause of a scene_calibration_test failure (3 of 7 cubes labelled).
  std::vector<Candidate> due_rechecks;
  for (size_t i = 0; i < result.objects.size(); ++i) {
    const ObjectResult& object = result.objects[i];
    if (!recognizer_ || observations[i].recognized) continue;  // recognized: a background result just came
    TrackInfo track;
    const bool tracked =
        params_.max_recognitions_per_frame > 0 && tracker_.lookup(stamp, object.centroid_camera, &track);
    // Pending: a track holding a label near a recheck still out. Never a new or unlabelled object
    // at that place (the scene reset, or another object put there): it is tried as usual. Before
    // 2026-12-22 any object near one was skipped: with the thread starved for seconds, the
    // suspected cause of a reset cubes_real scene with 3 of its 7 cubes labelled under load.
    const bool pending =
        tracked && track.has_label && std::any_of(outstanding.begin(), outstanding.end(), [&](const Vector3& c) {
          return (c - object.centroid_camera).norm() <= params_.tracking.gate_m;
        });
    if (pending) {
      observations[i].recheck_pending = true;
      ++result.timings.rechecks_pending;
      continue;
    }
    if (!tracked) {
      due.push_back(Candidate{i, 0, 0});
      continue;
    }
    const double period = track.labelled ? params_.recheck_period_s : params_.recheck_period_s / 5;
    if (stamp - track.last_attempt < from_seconds(period)) continue;
    (background_ && track.labelled ? due_rechecks : due).push_back(Candidate{i, 1, track.last_attempt});
  }
  const auto first_due_within_budget = [this](std::vector<Candidate>* candidates) {
    std::stable_sort(candidates->begin(), candidates->end(), [](const Candidate& a, const Candidate& b) {
      return a.priority != b.priority ? a.priority < b.priority : a.since < b.since;
    });
    const int budget = params_.max_recognitions_per_frame;
    if (budget > 0 && candidates->size() > static_cast<size_t>(budget)) candidates->resize(static_cast<size_t>(budget));
  };
  first_due_within_budget(&due);
  first_due_within_budget(&due_rechecks);
  // In the background: the rechecks of labelled objects, the upkeep. An object without a label
  // (seen for the first time, or not recognised yet) is still tried here, inside the frame, as
  // inline: someone may be waiting for its label, and frames can come faster than real time
  // (the simulator's FAST mode), which a thread of its own would fall behind.
  // While the thread is busy the rechecks wait (due again next frame), and their points are not
  // copied for nothing.
  if (!due_rechecks.empty() && !background_->busy()) {
    std::vector<BackgroundRecognition::Job> jobs;
    for (const Candidate& candidate : due_rechecks) {
      jobs.push_back({result.objects[candidate.index].centroid_camera, object_points[candidate.index]});
    }
    if (background_->submit(std::move(jobs))) {  // refused only if it became busy meanwhile
      for (const Candidate& candidate : due_rechecks) observations[candidate.index].attempted = true;
      result.timings.recognitions += static_cast<int>(due_rechecks.size());
      result.timings.handed_over = static_cast<int>(due_rechecks.size());
    }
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
