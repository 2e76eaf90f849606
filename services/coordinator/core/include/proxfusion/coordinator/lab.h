#pragma once
// What an experiment needs of the system, and nothing of how it gets it: move the arm, reset the
// simulated scene and read its ground truth, read the extrinsics and perception's objects, clear
// and update the calibration, run an exploration behaviour, report progress. The coordinator's
// adapter implements it over DDS (DdsLab); tests implement it with a fake. Frames: base (robot
// base, z up) and the camera's optical frame; units SI; stamps are robot time (ns).
//
// Each call blocks until the system answers. A step the system does not complete (a service that
// does not answer in time, a motion that fails) throws LabError, which ends the seed's try; the
// service shutting down throws LabStopped, which ends the experiment without recording anything.
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "proxfusion/common/geometry.h"
#include "proxfusion/common/time.h"
#include "proxfusion/coordinator/camera_to_base.h"

namespace proxfusion::coordinator {

class LabError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
class LabStopped : public std::runtime_error {
 public:
  LabStopped() : std::runtime_error("the coordinator is stopping") {}
};

/// The simulator's truth: for evaluation only (no decision of an experiment may use it).
struct GroundTruth {
  struct Object {
    std::string id, type;                ///< type "cube", "mesh:025_mug", ...
    Vector3 centroid = Vector3::Zero();  ///< base frame
    bool disturbed = false;
    Isometry3 X_BaseObject = Isometry3::Identity();  ///< the object frame (bottom centre, z up)
    bool grasped = false;                            ///< held by both fingers now
    bool has_handle = false;
    Vector3 handle_center = Vector3::Zero();  ///< base frame
    uint32_t handle_pixels_visible = 0;       ///< camera pixels on the handle (objects only, no robot)
    Vector3 extent = Vector3::Zero();         ///< m, the shape's axis-aligned size in its own frame
    /// The centroid in the arm's own frame: where the arm reports the point between its fingertips
    /// when that truly is on the centroid. It differs from `centroid` by the simulated arm's kinematic error; unset
    /// means the same as `centroid`.
    std::optional<Vector3> centroid_arm = std::nullopt;
  };
  std::string scene;
  uint32_t seed = 0, trial = 0;
  uint32_t collisions = 0;
  StampNs stamp = 0;
  std::vector<Object> objects;
};

/// One of perception's object lists.
struct VisionFrame {
  struct Object {
    uint32_t track_id = 0;
    std::string label;
    Vector3 p_Base = Vector3::Zero();           ///< centroid through the extrinsics perception used
    Vector3 p_Camera = Vector3::Zero();         ///< the same centroid, camera optical frame
    Vector3 box_center = Vector3::Zero();       ///< base: the centre of its points' axis-aligned bounds
    Vector3 extent = Vector3::Zero();           ///< m, the size of those bounds (base axes)
    Vector3 model_origin = Vector3::Zero();     ///< the recognised model's origin, base (a mug's: its axis, bottom)
    Vector3 model_up = Vector3::UnitZ();        ///< the recognised model's +z axis, base
    bool handle_visible = false;                ///< a mug's handle seen in this frame
    Vector3 handle_position = Vector3::Zero();  ///< mean of its points, base frame
    double handle_angle = 0.0;                  ///< rad, about the cup's axis from base +x
  };
  StampNs stamp = 0;             ///< of the camera frame
  StampNs extrinsics_stamp = 0;  ///< of the extrinsics perception used
  std::vector<Object> objects;
};

/// The table as perception published it: a x + b y + c z + d = 0 in base, unit normal up.
using TablePlane = Eigen::Vector4d;

/// The calibration service's state after a change, as it published it.
struct CalibrationState {
  /// 0 none, 1 translation, 2 averaged translation, 3 rigid transformation, 4 rigid transformation
  /// and camera scale
  int update = 0;
  uint32_t pair_count = 0;
  bool degenerate = false;
  std::string message;
  Isometry3 X_BaseCamera_corrected = Isometry3::Identity();
  double camera_xy_scale = 1.0;  ///< applied before X_BaseCamera_corrected (see CameraToBase)
  uint32_t revision = 0;
};

struct BehaviourCall {
  std::string behaviour;  ///< the exploration registry id
  Vector3 estimate = Vector3::Zero();
  double object_size = 0.0;
  double timeout_s = 0.0;
  std::map<std::string, double> parameters;
  Vector3 region_min = Vector3::Zero();  ///< a box in base, for region behaviours (search_region)
  Vector3 region_max = Vector3::Zero();
};

/// A proximity reading of a scan: S_i + x_i, base frame.
struct ScanSample {
  Vector3 p_Base = Vector3::Zero();
  int finger = 0;  ///< 0 left, 1 right
  int sensor = 0;
};

/// An object a behaviour found with the fingers (search_region), base frame.
struct FoundObject {
  std::string label = "unknown";                  ///< the recognised model, or "unknown"
  double confidence = 0.0;                        ///< 0..1
  Isometry3 X_BaseModel = Isometry3::Identity();  ///< when recognised
  Vector3 centre = Vector3::Zero();               ///< its axis in x, y; z midway between its support and its top
  Vector3 extent = Vector3::Zero();               ///< m, axis-aligned in base
  double top = 0.0;                               ///< base z of its highest point
  std::vector<Vector3> points;                    ///< the proximity points that outline it
};

struct BehaviourReply {
  enum class Status { kSucceeded, kFailed, kCancelled, kTimedOut, kRejected, kNoAnswer };
  Status status = Status::kNoAnswer;
  std::string message;
  std::map<std::string, Vector3> points;
  std::map<std::string, double> values;
  std::vector<Vector3> contact_points;
  std::vector<ScanSample> scan;
  std::vector<FoundObject> objects;
  int attempts = 0;
  int server_restarts = 0;  ///< exploration restarts the goal survived
};

/// finger_sensing's answer to a base-value measurement.
struct FingerBaseResult {
  bool ok = false;
  std::string message;  ///< why it was refused, or what was done
};

struct Progress {
  std::string experiment, phase, message;
  uint32_t seed = 0, seed_index = 0, seed_count = 0, step = 0;
  bool finished = false;
};

class Lab {
 public:
  virtual ~Lab() = default;
  /// Resets the simulated scene to `seed` (and to `scene`, a scene name or path, unless empty)
  /// and returns its truth once the simulator has.
  virtual GroundTruth reset_scene(uint32_t seed, const std::string& scene) = 0;
  /// The truth as of `not_before` or later.
  virtual GroundTruth ground_truth(StampNs not_before) = 0;
  /// Moves the tool (fingers down) to `position` (base, m) turned by `yaw` (rad); returns the
  /// robot time at which the arm reported it there. Throws LabError when it cannot.
  virtual StampNs move_arm(const Vector3& position, double yaw) = 0;
  /// The raw (AR-tag) extrinsics once they are averaged over at least `frames` tag frames taken
  /// at or after `not_before`, and the calibration has republished its correction on them.
  virtual std::pair<Isometry3, StampNs> settled_extrinsics(StampNs not_before, uint32_t frames) = 0;
  /// `frames` object lists of camera frames taken at or after `not_before`, computed with
  /// extrinsics of `extrinsics_not_before` or later; the table plane if perception has one.
  virtual std::vector<VisionFrame> vision(StampNs not_before, StampNs extrinsics_not_before, uint32_t frames,
                                          std::optional<TablePlane>* table) = 0;
  /// Forgets every calibration pair.
  virtual CalibrationState clear_calibration() = 0;
  /// Adds a vision/touch pair and returns the calibration as republished with it.
  virtual CalibrationState add_calibration_pair(const std::string& object_id, const Vector3& p_Camera,
                                                const Vector3& p_Base) = 0;
  /// Runs an exploration behaviour to its end (result, timeout or no answer).
  virtual BehaviourReply run_behaviour(const BehaviourCall& call) = 0;
  /// Measures the finger sensors' base values c again from `samples` readings and puts them in
  /// use (finger_sensing's MEASURE_BASE, every sensor). The caller has put the hand where nothing
  /// is in the sensors' range. A refusal (a saturated reading, too few readings) or no answer
  /// within `timeout_s` (wall) comes back as !ok; the values in use are then unchanged.
  virtual FingerBaseResult measure_finger_base(uint32_t samples, double timeout_s) = 0;
  /// The camera's points (optical frame, m; finite only) of one frame taken at or after `not_before`.
  virtual std::vector<Vector3> camera_points(StampNs not_before) = 0;
  /// The latest extrinsics: the raw (AR-tag) and the corrected ones the calibration published,
  /// with the camera scale that goes with them (1 when none was fitted).
  virtual std::pair<Isometry3, CameraToBase> latest_extrinsics() = 0;
  virtual void progress(const Progress& progress) = 0;
};

}  // namespace proxfusion::coordinator
