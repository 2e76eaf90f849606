#pragma once
// Tracking of found objects (paper §IV.C): an object keeps its track id, and its label while the
// label is fresh, through frames where matching fails or the arm hides it, by centroid proximity
// within a time window. Time is the data's (message stamps; simulated time in fast mode), never
// the wall clock. Centroids are compared in the camera frame, which does not move when the
// extrinsics are corrected.
#include <cstdint>
#include <string>
#include <vector>

#include "proxfusion/common/geometry.h"
#include "proxfusion/common/time.h"

namespace proxfusion::perception {

struct TrackingParams {
  double gate_m = 0.03;          ///< an observation belongs to a track this close
  double track_timeout_s = 2.0;  ///< a track unseen this long expires
  double label_hold_s = 5.0;     ///< a label is carried this long after its last recognition
};

struct Observation {
  Vector3 centroid = Vector3::Zero();  ///< camera frame
  bool attempted = false;              ///< recognition was tried this frame
  bool recheck_pending = false;        ///< a recheck is still running: the label is kept, however old
  bool recognized = false;
  std::string label;  ///< when recognized
  double confidence = 0.0;
  Isometry3 pose = Isometry3::Identity();  ///< X_CameraModel when recognized
};

struct TrackedObservation {
  uint32_t track_id = 0;
  std::string label;        ///< "unknown" when none is held
  double confidence = 0.0;  ///< of the recognition the label came from
  bool recognized_this_frame = false;
  Isometry3 pose = Isometry3::Identity();  ///< recognised pose, moved with the centroid since
  bool has_pose = false;
};

/// What a live track knows, for deciding whether an object needs recognising again.
struct TrackInfo {
  uint32_t track_id = 0;
  bool labelled = false;     ///< holds a label recognised within the hold
  bool has_label = false;    ///< holds a label, however old
  StampNs last_attempt = 0;  ///< stamp of the last frame recognition was tried
};

/// An object another replica of this perception published (replicas sharing one camera's frames
/// keep one set of track ids by adopting each other's results).
struct SharedTrack {
  uint32_t track_id = 0;
  Vector3 centroid = Vector3::Zero();  ///< camera frame
  std::string label;                   ///< empty when it held none
  double confidence = 0.0;
  bool recognized_this_frame = false;
  Isometry3 pose = Isometry3::Identity();  ///< X_CameraModel when labelled
};

/// Ids a tracker gives new tracks: 1, 2, 3, ... alone; with replicas sharing the frames
/// (`id_slot` set), slot + 1 + kIdStride * k, so that replicas never give one id at once.
inline constexpr uint32_t kIdStride = 16;

class Tracker {
 public:
  explicit Tracker(const TrackingParams& params) : params_(params) {}

  /// Replicas sharing one stream: this one's slot (0 .. kIdStride-1) for the ids it gives.
  void set_id_slot(uint32_t slot) { id_slot_ = static_cast<int>(slot % kIdStride); }

  /// Takes in another replica's results for a frame of `stamp` (ignored when older than the
  /// timeout): a track with the same id follows it; else the nearest live track within the gate
  /// takes the lower of the two ids (so replicas converge on one id per object); else a track is
  /// started with its id. A local track with that id elsewhere (a collision of ids given by two
  /// replicas) gets a new id. Labels are taken over with their recognition time.
  void adopt(StampNs stamp, const std::vector<SharedTrack>& tracks);

  /// The live track nearest to `centroid` within the gate at `stamp`, if any (changes nothing).
  /// None at a stamp that will restart tracking (older than the last by more than the timeout).
  bool lookup(StampNs stamp, const Vector3& centroid, TrackInfo* info) const;

  /// Associates this frame's observations with the live tracks (nearest first, within the gate),
  /// starts tracks for the rest and expires old ones. One result per observation, same order.
  /// A stamp older than the last one by more than the timeout restarts tracking (a replayed or
  /// restarted source).
  std::vector<TrackedObservation> update(StampNs stamp, const std::vector<Observation>& observations);

  size_t live_tracks() const { return tracks_.size(); }
  uint64_t restarts() const { return restarts_; }

 private:
  struct Track {
    uint32_t id = 0;
    Vector3 centroid = Vector3::Zero();
    StampNs last_seen = 0;
    std::string label;  ///< empty: never recognised
    double confidence = 0.0;
    StampNs last_recognized = 0;
    StampNs last_attempt = 0;
    Isometry3 pose = Isometry3::Identity();
    Vector3 centroid_at_pose = Vector3::Zero();
  };
  TrackingParams params_;
  uint32_t new_id();

  std::vector<Track> tracks_;
  uint32_t next_id_ = 1;
  int id_slot_ = -1;  ///< < 0: alone (ids 1, 2, 3, ...)
  StampNs last_stamp_ = 0;
  bool started_ = false;
  uint64_t restarts_ = 0;
};

}  // namespace proxfusion::perception
