// Tracking (paper §IV.C): ids and labels survive failed matches and occlusion within the windows
// of message time; tracks expire.
#include <gtest/gtest.h>

#include "proxfusion/perception/tracker.h"

namespace proxfusion::perception {
namespace {

constexpr StampNs kMs = 1'000'000;

Observation seen(const Vector3& centroid) {
  Observation o;
  o.centroid = centroid;
  return o;
}
Observation recognized(const Vector3& centroid, const std::string& label, double confidence) {
  Observation o = seen(centroid);
  o.attempted = o.recognized = true;
  o.label = label;
  o.confidence = confidence;
  o.pose = Isometry3::Identity();
  o.pose.translation() = centroid - Vector3(0, 0, 0.0125);
  return o;
}

TrackingParams params() {
  TrackingParams p;
  p.gate_m = 0.03;
  p.track_timeout_s = 2.0;
  p.label_hold_s = 5.0;
  return p;
}

TEST(Tracker, AnObjectKeepsItsIdAsItMovesWithinTheGate) {
  Tracker tracker(params());
  const auto a = tracker.update(0, {seen({0.5, 0, 1})});
  const auto b = tracker.update(33 * kMs, {seen({0.51, 0.005, 1})});
  const auto c = tracker.update(66 * kMs, {seen({0.53, 0.01, 1})});
  EXPECT_EQ(a[0].track_id, b[0].track_id);
  EXPECT_EQ(b[0].track_id, c[0].track_id);
  EXPECT_EQ(c[0].label, "unknown");
  const auto far = tracker.update(100 * kMs, {seen({0.7, 0, 1})});  // 17 cm: another object
  EXPECT_NE(far[0].track_id, a[0].track_id);
}

TEST(Tracker, TheLabelIsCarriedThroughFramesWhereMatchingFails) {
  Tracker tracker(params());
  const auto first = tracker.update(0, {recognized({0.5, 0, 1}, "wooden_cube", 0.9)});
  EXPECT_TRUE(first[0].recognized_this_frame);
  const auto next = tracker.update(100 * kMs, {seen({0.505, 0, 1})});
  EXPECT_EQ(next[0].track_id, first[0].track_id);
  EXPECT_EQ(next[0].label, "wooden_cube");
  EXPECT_FALSE(next[0].recognized_this_frame);
  EXPECT_DOUBLE_EQ(next[0].confidence, 0.9);
  ASSERT_TRUE(next[0].has_pose);
  // The carried pose follows the centroid.
  EXPECT_NEAR(next[0].pose.translation().x(), 0.505, 1e-12);
}

TEST(Tracker, ALabelNotConfirmedWithinTheHoldTimeIsDropped) {
  Tracker tracker(params());
  tracker.update(0, {recognized({0.5, 0, 1}, "025_mug", 0.8)});
  for (StampNs t = 500 * kMs; t <= 5000 * kMs; t += 500 * kMs) {
    EXPECT_EQ(tracker.update(t, {seen({0.5, 0, 1})})[0].label, "025_mug") << t;
  }
  const auto late = tracker.update(5500 * kMs, {seen({0.5, 0, 1})});
  EXPECT_EQ(late[0].label, "unknown");
}

TEST(Tracker, AnObjectHiddenByTheArmComesBackWithItsIdAndLabel) {
  Tracker tracker(params());
  const auto before = tracker.update(0, {recognized({0.5, 0, 1}, "wooden_cube", 0.9), seen({0.6, 0, 1})});
  for (StampNs t = 100 * kMs; t <= 1500 * kMs; t += 100 * kMs)
    tracker.update(t, {seen({0.6, 0, 1})});  // the cube hidden
  const auto after = tracker.update(1600 * kMs, {seen({0.5, 0.004, 1}), seen({0.6, 0, 1})});
  EXPECT_EQ(after[0].track_id, before[0].track_id);
  EXPECT_EQ(after[0].label, "wooden_cube");
  EXPECT_EQ(after[1].track_id, before[1].track_id);
}

TEST(Tracker, TracksUnseenForLongerThanTheTimeoutExpire) {
  Tracker tracker(params());
  const auto before = tracker.update(0, {recognized({0.5, 0, 1}, "wooden_cube", 0.9)});
  EXPECT_EQ(tracker.live_tracks(), 1u);
  // Simulated time may run far ahead of the wall clock: only stamps count.
  const auto after = tracker.update(2100 * kMs, {seen({0.5, 0, 1})});
  EXPECT_NE(after[0].track_id, before[0].track_id);
  EXPECT_EQ(after[0].label, "unknown");
  tracker.update(4500 * kMs, {});
  EXPECT_EQ(tracker.live_tracks(), 0u);
}

TEST(Tracker, EachTrackTakesItsNearestObservation) {
  Tracker tracker(params());
  const auto a = tracker.update(0, {seen({0.50, 0, 1}), seen({0.54, 0, 1})});
  // Both now within 3 cm of both old centroids; nearest pairs win.
  const auto b = tracker.update(33 * kMs, {seen({0.535, 0, 1}), seen({0.515, 0, 1})});
  EXPECT_EQ(b[0].track_id, a[1].track_id);
  EXPECT_EQ(b[1].track_id, a[0].track_id);
}

TEST(Tracker, TimeGoingBackRestartsTracking) {
  Tracker tracker(params());
  tracker.update(100'000 * kMs, {recognized({0.5, 0, 1}, "wooden_cube", 0.9)});
  const auto restarted = tracker.update(0, {seen({0.5, 0, 1})});
  EXPECT_EQ(restarted[0].label, "unknown");
  EXPECT_EQ(tracker.restarts(), 1u);
}

TEST(Tracker, LookupTellsWhenAnObjectWasLastTried) {
  Tracker tracker(params());
  tracker.update(0, {recognized({0.5, 0, 1}, "wooden_cube", 0.9)});
  tracker.update(200 * kMs, {seen({0.5, 0, 1})});
  TrackInfo info;
  ASSERT_TRUE(tracker.lookup(300 * kMs, {0.51, 0, 1}, &info));
  EXPECT_TRUE(info.labelled);
  EXPECT_EQ(info.last_attempt, 0);
  EXPECT_FALSE(tracker.lookup(300 * kMs, {0.6, 0, 1}, &info));
}

// ---- replicas sharing the frames: each adopts the others' results

SharedTrack shared(uint32_t id, const Vector3& centroid, const std::string& label = "", bool recognized = false) {
  SharedTrack t;
  t.track_id = id;
  t.centroid = centroid;
  t.label = label;
  t.confidence = label.empty() ? 0.0 : 0.9;
  t.recognized_this_frame = recognized;
  return t;
}

TEST(TrackerSharing, ReplicasGiveIdsFromTheirOwnSlotsSoTheyNeverGiveOneIdAtOnce) {
  Tracker a(params()), b(params());
  a.set_id_slot(0);
  b.set_id_slot(1);
  const auto from_a = a.update(0, {seen({0.5, 0, 1}), seen({0.7, 0, 1})});
  const auto from_b = b.update(0, {seen({0.9, 0, 1})});
  EXPECT_EQ(from_a[0].track_id, 1u);
  EXPECT_EQ(from_a[1].track_id, 1u + kIdStride);
  EXPECT_EQ(from_b[0].track_id, 2u);
}

TEST(TrackerSharing, AnAdoptedTrackKeepsItsIdInTheNextOwnFrame) {
  Tracker b(params());
  b.set_id_slot(1);
  b.adopt(0, {shared(17, {0.5, 0, 1}, "mug", true)});
  const auto next = b.update(33 * kMs, {seen({0.505, 0, 1})});
  EXPECT_EQ(next[0].track_id, 17u);
  EXPECT_EQ(next[0].label, "mug");  // the other replica's recognition counts here too
  EXPECT_TRUE(next[0].has_pose);
}

TEST(TrackerSharing, TwoIdsForOneObjectConvergeOnTheLowerOne) {
  Tracker a(params()), b(params());
  a.set_id_slot(0);
  b.set_id_slot(1);
  // Both saw the new object before hearing each other: a gave 1 + 16, b gave 2.
  a.update(0, {seen({0.3, 0, 1}), seen({0.5, 0, 1})});  // 1, 17
  const auto b_first = b.update(33 * kMs, {seen({0.5, 0.002, 1})});
  ASSERT_EQ(b_first[0].track_id, 2u);
  a.adopt(33 * kMs, {shared(2, {0.5, 0.002, 1})});
  b.adopt(0, {shared(1, {0.3, 0, 1}), shared(17, {0.5, 0, 1})});
  // a keeps 2 (lower than its 17); b already has 2 (lower than a's 17) and takes a's other object.
  EXPECT_EQ(a.update(66 * kMs, {seen({0.5, 0.001, 1})})[0].track_id, 2u);
  const auto b_next = b.update(100 * kMs, {seen({0.3, 0, 1}), seen({0.5, 0.001, 1})});
  EXPECT_EQ(b_next[0].track_id, 1u);
  EXPECT_EQ(b_next[1].track_id, 2u);
}

TEST(TrackerSharing, AnIdGivenTwiceToDifferentObjectsIsResolvedByRenamingOurs) {
  Tracker b(params());
  b.set_id_slot(1);
  const auto own = b.update(0, {seen({0.9, 0, 1})});
  ASSERT_EQ(own[0].track_id, 2u);
  b.adopt(0, {shared(2, {0.2, 0, 1})});  // another object, same id (slots changed hands)
  const auto next = b.update(33 * kMs, {seen({0.9, 0, 1}), seen({0.2, 0, 1})});
  EXPECT_NE(next[0].track_id, 2u);
  EXPECT_EQ(next[1].track_id, 2u);
}

TEST(TrackerSharing, AReplicaNeverGivesAnIdTheGroupAlreadyUses) {
  // b took over slot 0 after a replica left, and has heard ids of that slot up to 33 (= 1 + 2 * 16).
  Tracker b(params());
  b.set_id_slot(0);
  b.adopt(0, {shared(1, {0.1, 0, 1}), shared(33, {0.3, 0, 1})});
  const auto next = b.update(33 * kMs, {seen({0.1, 0, 1}), seen({0.3, 0, 1}), seen({0.6, 0, 1})});
  EXPECT_EQ(next[0].track_id, 1u);
  EXPECT_EQ(next[1].track_id, 33u);
  EXPECT_GT(next[2].track_id, 33u);                   // a new object: past every id heard
  EXPECT_EQ((next[2].track_id - 1) % kIdStride, 0u);  // and still of its slot
}

TEST(Tracker, AfterASourceRestartTheNewRunsFramesAreNotTakenForRestartsAgain) {
  Tracker tracker(params());
  tracker.update(100'000 * kMs, {seen({0.5, 0, 1})});
  const auto first = tracker.update(1'000 * kMs, {seen({0.5, 0, 1})});  // time went back: restart
  const auto second = tracker.update(1'033 * kMs, {seen({0.5, 0, 1})});
  EXPECT_EQ(tracker.restarts(), 1u);
  EXPECT_EQ(first[0].track_id, second[0].track_id);
}

TEST(TrackerSharing, ResultsOlderThanTheTimeoutAreIgnored) {
  Tracker b(params());
  b.update(10'000 * kMs, {seen({0.9, 0, 1})});
  b.adopt(1'000 * kMs, {shared(5, {0.2, 0, 1})});
  EXPECT_EQ(b.live_tracks(), 1u);
}

}  // namespace
}  // namespace proxfusion::perception
