#include "proxfusion/perception/tracker.h"

#include <algorithm>
#include <tuple>

namespace proxfusion::perception {

bool Tracker::lookup(StampNs stamp, const Vector3& centroid, TrackInfo* info) const {
  const StampNs timeout = from_seconds(params_.track_timeout_s);
  if (started_ && stamp + timeout < last_stamp_) return false;  // update() will restart: no track holds
  const Track* best = nullptr;
  double best_distance = params_.gate_m;
  for (const Track& t : tracks_) {
    const double d = (t.centroid - centroid).norm();
    if (stamp - t.last_seen <= timeout && d <= best_distance) {
      best = &t;
      best_distance = d;
    }
  }
  if (!best) return false;
  info->track_id = best->id;
  info->has_label = !best->label.empty();
  info->labelled = info->has_label && stamp - best->last_recognized <= from_seconds(params_.label_hold_s);
  info->last_attempt = best->last_attempt;
  return true;
}

std::vector<TrackedObservation> Tracker::update(StampNs stamp, const std::vector<Observation>& observations) {
  const StampNs timeout = from_seconds(params_.track_timeout_s);
  if (started_ && stamp + timeout < last_stamp_) {  // time went back: a new run of the source
    tracks_.clear();
    ++restarts_;
    last_stamp_ = stamp;  // the new run's time from here (else every later frame restarts again)
  }
  started_ = true;
  last_stamp_ = std::max(last_stamp_, stamp);
  tracks_.erase(
      std::remove_if(tracks_.begin(), tracks_.end(), [&](const Track& t) { return stamp - t.last_seen > timeout; }),
      tracks_.end());

  // Nearest pairs first, each track and observation used once.
  std::vector<std::tuple<double, size_t, size_t>> pairs;
  for (size_t o = 0; o < observations.size(); ++o) {
    for (size_t t = 0; t < tracks_.size(); ++t) {
      const double d = (observations[o].centroid - tracks_[t].centroid).norm();
      if (d <= params_.gate_m) pairs.emplace_back(d, o, t);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<int> track_of(observations.size(), -1);
  std::vector<bool> taken(tracks_.size(), false);
  for (const auto& [d, o, t] : pairs) {
    if (track_of[o] >= 0 || taken[t]) continue;
    track_of[o] = static_cast<int>(t);
    taken[t] = true;
  }
  for (size_t o = 0; o < observations.size(); ++o) {
    if (track_of[o] >= 0) continue;
    Track track;
    track.id = new_id();
    track.centroid = observations[o].centroid;
    tracks_.push_back(track);
    track_of[o] = static_cast<int>(tracks_.size() - 1);
  }

  const StampNs hold = from_seconds(params_.label_hold_s);
  std::vector<TrackedObservation> out(observations.size());
  for (size_t o = 0; o < observations.size(); ++o) {
    const Observation& observation = observations[o];
    Track& track = tracks_[static_cast<size_t>(track_of[o])];
    track.centroid = observation.centroid;
    track.last_seen = stamp;
    if (observation.attempted) track.last_attempt = stamp;
    if (observation.recognized) {
      track.label = observation.label;
      track.confidence = observation.confidence;
      track.last_recognized = stamp;
      track.pose = observation.pose;
      track.centroid_at_pose = observation.centroid;
    } else if (!track.label.empty() && !observation.recheck_pending && stamp - track.last_recognized > hold) {
      track.label.clear();  // the label is too old to be trusted
    }
    TrackedObservation& result = out[o];
    result.track_id = track.id;
    result.recognized_this_frame = observation.recognized;
    if (track.label.empty()) {
      result.label = "unknown";
    } else {
      result.label = track.label;
      result.confidence = track.confidence;
      result.has_pose = true;
      result.pose = track.pose;
      // The object may have moved a little since it was recognised: the pose follows its centroid.
      result.pose.translation() += observation.centroid - track.centroid_at_pose;
    }
  }
  return out;
}

uint32_t Tracker::new_id() {
  if (id_slot_ < 0) return next_id_++;
  // Each replica's ids are its slot plus multiples of the stride; next_id_ counts the multiples,
  // and one that a live track holds already (adopted, or given under another slot) is skipped.
  for (;;) {
    const uint32_t id = static_cast<uint32_t>(id_slot_) + 1 + kIdStride * (next_id_++ - 1);
    const bool live = std::any_of(tracks_.begin(), tracks_.end(), [&](const Track& t) { return t.id == id; });
    if (!live) return id;
  }
}

void Tracker::adopt(StampNs stamp, const std::vector<SharedTrack>& shared) {
  const StampNs timeout = from_seconds(params_.track_timeout_s);
  if (started_ && stamp + timeout < last_stamp_) return;  // too old to say anything about now
  for (const SharedTrack& s : shared) {
    if (s.track_id == 0) continue;
    // Our counter moves past every id the group gave, so that a replica that restarted (or
    // changed slot) does not give an id the others use for a long-lived object.
    next_id_ = std::max(next_id_, (s.track_id - 1) / kIdStride + 2);
    Track* same = nullptr;
    Track* nearest = nullptr;
    double nearest_distance = params_.gate_m;
    for (Track& t : tracks_) {
      const double d = (t.centroid - s.centroid).norm();
      if (t.id == s.track_id) {
        if (d <= params_.gate_m) {
          same = &t;
        } else {
          t.id = new_id();  // two replicas gave one id to two objects: ours gets another
        }
      } else if (stamp - t.last_seen <= timeout && d <= nearest_distance) {
        nearest = &t;
        nearest_distance = d;
      }
    }
    Track* track = same;
    if (!track && nearest) {
      track = nearest;
      track->id = std::min(track->id, s.track_id);
    }
    if (!track) {
      tracks_.emplace_back();
      track = &tracks_.back();
      track->id = s.track_id;
    }
    if (stamp >= track->last_seen) {
      track->centroid = s.centroid;
      track->last_seen = stamp;
    }
    if (!s.label.empty() && s.label != "unknown" && (s.recognized_this_frame || track->label.empty())) {
      track->label = s.label;
      track->confidence = s.confidence;
      track->pose = s.pose;
      track->centroid_at_pose = s.centroid;
      // The other replica holds the label at `stamp` (it recognised it then, or within its hold).
      track->last_recognized = std::max(track->last_recognized, stamp);
      if (s.recognized_this_frame) track->last_attempt = std::max(track->last_attempt, stamp);
    }
  }
  started_ = true;
  last_stamp_ = std::max(last_stamp_, stamp);
}

}  // namespace proxfusion::perception
