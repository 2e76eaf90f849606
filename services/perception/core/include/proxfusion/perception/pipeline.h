#pragma once
// One frame through the whole perception chain: segmentation -> recognition of each cluster ->
// tracking -> vision handle detection, with results in the cloud's frame and in an output frame
// (base, through the extrinsics). No DDS, no PCL type.
#include <memory>
#include <string>
#include <vector>

#include "proxfusion/perception/handle.h"
#include "proxfusion/perception/recognition.h"
#include "proxfusion/perception/segmentation.h"
#include "proxfusion/perception/tracker.h"

namespace proxfusion::perception {

struct PipelineParams {
  SegmentationParams segmentation;
  bool recognition_enabled = true;
  RecognitionParams recognition;
  /// Recognition budget: objects recognised per frame at most (0: all). New objects go first,
  /// then those whose last try is oldest; a labelled object is tried again after
  /// recheck_period_s, an unlabelled one after a fifth of it (message stamps). Between tries
  /// the tracker carries labels, so a frame costs segmentation plus a few recognitions.
  int max_recognitions_per_frame = 2;
  double recheck_period_s = 1.0;
  /// Recheck labelled objects (every recheck_period_s) on a thread of the pipeline's own (see
  /// BackgroundRecognition in pipeline.cpp): a frame's objects do not wait for the rechecks; a
  /// result reaches the tracker with the first frame processed after it is done, and until then
  /// the object keeps its label (past the tracker's hold, up to 10 s real time). Objects without
  /// a label (new, or not recognised yet) are still tried inside the frame, with a budget of
  /// their own (max_recognitions_per_frame each). False: every try inside process().
  bool recognize_in_background = false;
  int background_nice = 5;  ///< of that thread (Linux nice, 0-19)
  TrackingParams tracking;
  HandleParams handle;
  size_t min_finite_points = 100;
};

struct ObjectResult {
  uint32_t track_id = 0;
  std::string label = "unknown";
  double confidence = 0.0;
  bool recognized_this_frame = false;
  int model = -1;            ///< library index of the label, -1 for unknown
  std::vector<int> indices;  ///< into the cloud
  // cloud (camera) frame
  Vector3 centroid_camera = Vector3::Zero();
  Isometry3 pose_camera = Isometry3::Identity();  ///< X_CameraModel; unknown: at the centroid
  // output frame (X_OutCamera applied)
  Vector3 centroid = Vector3::Zero();
  Vector3 extent = Vector3::Zero();      ///< axis-aligned in the output frame
  Vector3 box_center = Vector3::Zero();  ///< the centre of those bounds (a container's: its middle, unlike
                                         ///< the centroid, which leans to the side the camera sees)
  Isometry3 pose = Isometry3::Identity();
  size_t point_count = 0;
  bool handle_checked = false;                ///< the label's model has a handle
  HandleResult handle;                        ///< cloud frame
  Vector3 handle_position = Vector3::Zero();  ///< output frame
  double handle_angle = 0.0;                  ///< output frame, about the table normal from +x
  Instance instance;                          ///< the accepted recognition this frame (if any)
};

struct FrameTimings {
  double segmentation_ms = 0, recognition_ms = 0, total_ms = 0;
  int recognitions = 0;        ///< objects recognition was tried on (in the background: handed over)
  int handed_over = 0;         ///< of `recognitions`, those handed to the background thread
  int background_results = 0;  ///< in the background: results given to this frame's objects
  int background_errors = 0;   ///< in the background: recognitions that threw (objects left unlabelled)
  int rechecks_pending = 0;    ///< in the background: objects whose recheck was running (labels held)
};

struct FrameResult {
  bool ok = false;
  std::string failure;              ///< the cloud was unusable or had no table
  bool malformed = false;           ///< failure is the cloud's fault (counted as malformed)
  SegmentationResult segmentation;  ///< cloud frame
  Plane table_out;                  ///< table plane in the output frame, normal up
  Vector3 table_centroid_out = Vector3::Zero();
  std::vector<ObjectResult> objects;
  FrameTimings timings;
};

class Pipeline {
 public:
  /// `library` may be null when recognition is disabled.
  Pipeline(const PipelineParams& params, std::shared_ptr<const ModelLibrary> library);
  ~Pipeline();

  /// `X_OutCamera` maps the cloud's frame to the output frame (identity: results in the cloud's
  /// frame). The table normal points to the camera's side ("up" for a camera above the table).
  FrameResult process(const Cloud& cloud, StampNs stamp, const Isometry3& X_OutCamera);
  /// In the background: true while a recognition is running (for tests).
  bool background_busy() const;
  /// In the background, for tests: while held, the thread starts no batch (one handed over waits
  /// and stays outstanding), as a thread starved of the cores would.
  void hold_background_for_test(bool held);

  const PipelineParams& params() const { return params_; }
  const Recognizer* recognizer() const { return recognizer_.get(); }
  const Tracker& tracker() const { return tracker_; }
  /// Replicas sharing the frames: see Tracker::adopt and Tracker::set_id_slot.
  Tracker& tracker() { return tracker_; }

 private:
  PipelineParams params_;
  std::shared_ptr<const ModelLibrary> library_;
  std::unique_ptr<Recognizer> recognizer_;
  Tracker tracker_;
  class BackgroundRecognition;
  std::unique_ptr<BackgroundRecognition> background_;  ///< null unless recognize_in_background
};

}  // namespace proxfusion::perception
