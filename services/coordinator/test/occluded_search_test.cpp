// The occluded search's experiment on a fake lab: a basket the camera sees from outside, objects
// inside it only the truth knows, and a search_region whose answer each test chooses; the
// scoring, the region from vision or config, retries, resume and the report's outputs.
#include "proxfusion/coordinator/occluded_search.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>

#include "proxfusion/common/filesystem.h"
#include "proxfusion/coordinator/occluded_report.h"
#include "proxfusion/coordinator/scene_calibration_report.h"

namespace proxfusion::coordinator {
namespace {

constexpr double kDeg = M_PI / 180.0;
const Vector3 kShakerExtent(0.04, 0.04, 0.08);  // a cylinder of radius 2 cm, 8 cm high
const Vector3 kCanExtent(0.066, 0.066, 0.101);

Isometry3 pose_at(const Vector3& at, double yaw = 0.0) {
  Isometry3 X = Isometry3::Identity();
  X.translation() = at;
  X.linear() = Eigen::AngleAxisd(yaw, Vector3::UnitZ()).toRotationMatrix();
  return X;
}

struct FakeObject {
  std::string id, label;
  Isometry3 X_BaseObject;
  Vector3 extent;
};

// The basket of the `basket` scene (0.22 x 0.18 x 0.14 m outside, walls and floor 5 mm) on a
// table at z = 0, seen by the camera as a cluster whose box is `vision_error` off the truth.
class BasketLab : public Lab {
 public:
  BasketLab() { scene("basket"); }

  Vector3 basket_at = Vector3(0.59, 0.05, 0.0);
  Vector3 basket_size = Vector3(0.22, 0.18, 0.14);
  Vector3 vision_error = Vector3(0.003, -0.002, 0.001);
  bool container_visible = true;
  std::vector<FakeObject> inside;
  std::function<BehaviourReply(const BehaviourCall&)> search = [this](const BehaviourCall& c) { return fingers(c); };
  int resets = 0, searches = 0, vision_calls = 0, calibration_pairs = 0;
  std::vector<std::string> scenes;
  std::vector<BehaviourCall> calls;

  // The objects each scene holds (the seed moves the shaker, as robot_sim's random_pose does).
  void scene(const std::string& name, uint32_t seed = 1) {
    scene_ = name;
    inside.clear();
    const Vector3 shaker(0.62 + 0.01 * (seed % 3), 0.03 + 0.01 * (seed % 4), 0.005);
    if (name == "basket") inside.push_back({"salt_shaker", "salt_shaker", pose_at(shaker, 0.3 * seed), kShakerExtent});
    if (name == "basket_two") {
      inside.push_back({"salt_shaker", "salt_shaker", pose_at(shaker), kShakerExtent});
      inside.push_back({"soup_can", "005_tomato_soup_can", pose_at(Vector3(0.54, 0.08, 0.005)), kCanExtent});
    }
    if (name == "basket_soup_can")
      inside.push_back({"soup_can", "005_tomato_soup_can", pose_at(Vector3(0.55, 0.02, 0.005)), kCanExtent});
  }
  void push(const std::string& id, const Vector3& by) {
    for (auto& o : inside) {
      if (o.id == id) o.X_BaseObject.translation() += by;
    }
  }

  GroundTruth reset_scene(uint32_t seed, const std::string& name) override {
    ++resets;
    scenes.push_back(name);
    scene(name, seed);
    seed_ = seed;
    ++trial_;
    return ground_truth(0);
  }
  GroundTruth ground_truth(StampNs) override {
    GroundTruth t;
    t.scene = scene_;
    t.seed = seed_;
    t.trial = trial_;
    t.collisions = collisions_;
    if (scene_ == "cubes") {
      for (const auto& c : cubes_) {
        GroundTruth::Object cube{"cube_" + std::to_string(t.objects.size()), "cube", c};
        cube.X_BaseObject = pose_at(c - Vector3(0, 0, 0.0125));
        cube.extent = Vector3::Constant(0.025);
        t.objects.push_back(cube);
      }
      return t;
    }
    GroundTruth::Object basket{"basket", "basket", basket_at + Vector3(0, 0, 0.03)};
    basket.X_BaseObject = pose_at(basket_at);
    basket.extent = basket_size;
    t.objects.push_back(basket);
    for (const auto& o : inside) {
      GroundTruth::Object object{o.id, o.label, o.X_BaseObject * Vector3(0, 0, 0.5 * o.extent.z())};
      object.X_BaseObject = o.X_BaseObject;
      object.extent = o.extent;
      t.objects.push_back(object);
    }
    return t;
  }
  StampNs move_arm(const Vector3&, double) override { return stamp_ += 1000; }
  std::pair<Isometry3, StampNs> settled_extrinsics(StampNs, uint32_t) override { return {X_raw(), stamp_}; }
  std::vector<VisionFrame> vision(StampNs, StampNs, uint32_t frames, std::optional<TablePlane>* table) override {
    ++vision_calls;
    std::vector<VisionFrame> out(frames);
    for (auto& f : out) {
      if (scene_ == "cubes") {
        uint32_t track = 10;
        for (const auto& c : cubes_) f.objects.push_back({track++, "cube", c, X_true_.inverse() * c});
        continue;
      }
      // A small cluster beside the basket (a cube on the table): too small to be the container.
      VisionFrame::Object cube{3, "unknown", Vector3(0.40, -0.2, 0.0125), Vector3::Zero()};
      cube.box_center = cube.p_Base;
      cube.extent = Vector3::Constant(0.025);
      f.objects.push_back(cube);
      if (!container_visible) continue;
      // The basket's points: its outer box up to the rim, off by the vision error. Its centroid
      // leans towards the camera (+x).
      VisionFrame::Object basket{7, "unknown", basket_at + Vector3(0.04, 0, 0.08), Vector3::Zero()};
      basket.box_center = basket_at + Vector3(0, 0, 0.5 * basket_size.z()) + vision_error;
      basket.extent = basket_size;
      f.objects.push_back(basket);
    }
    *table = TablePlane(0, 0, 1, 0);
    return out;
  }
  CalibrationState clear_calibration() override { return {}; }
  CalibrationState add_calibration_pair(const std::string&, const Vector3&, const Vector3&) override {
    ++calibration_pairs;
    CalibrationState s;
    s.update = 1;
    s.pair_count = 1;
    s.X_BaseCamera_corrected = X_true_;
    return s;
  }
  BehaviourReply run_behaviour(const BehaviourCall& call) override {
    if (call.behaviour == "search_region") {
      ++searches;
      calls.push_back(call);
      return search(call);
    }
    BehaviourReply r;  // find_object_centroid on a cube: the true centroid
    r.status = BehaviourReply::Status::kSucceeded;
    Vector3 best = cubes_[0];
    for (const auto& c : cubes_) {
      if ((c - call.estimate).norm() < (best - call.estimate).norm()) best = c;
    }
    r.points["centroid"] = best;
    return r;
  }
  FingerBaseResult measure_finger_base(uint32_t, double) override { return {true, "measured"}; }
  std::vector<Vector3> camera_points(StampNs) override { return {}; }
  std::pair<Isometry3, CameraToBase> latest_extrinsics() override { return {X_raw(), X_true_}; }
  void progress(const Progress& p) override { phases.push_back(p.phase); }
  std::vector<std::string> phases;

  // Fingers that find every object inside the region 4 mm off its true centre, recognise it,
  // and report a descent on the bottom, a false bottom on each object and an outline probe.
  BehaviourReply fingers(const BehaviourCall& call) {
    BehaviourReply r;
    r.status = BehaviourReply::Status::kSucceeded;
    int descent = 0;
    const auto add_descent = [&](const Vector3& at, int kind) {
      char name[32];
      std::snprintf(name, sizeof name, "descent_%03d", descent++);
      r.points[name] = at;
      r.values[std::string(name) + "_kind"] = kind;
    };
    add_descent(Vector3(call.region_min.x() + 0.01, call.region_min.y() + 0.01, call.region_min.z()), 0);
    for (const auto& o : inside) {
      const Vector3 centre = o.X_BaseObject * Vector3(0, 0, 0.5 * o.extent.z());
      if ((centre.head<2>() - call.region_min.head<2>()).minCoeff() < 0 ||
          (call.region_max.head<2>() - centre.head<2>()).minCoeff() < 0)
        continue;
      add_descent(Vector3(centre.x(), centre.y(), centre.z() + 0.5 * o.extent.z()), 1);
      add_descent(centre + Vector3(0.03, 0, 0), 3);
      FoundObject f;
      f.label = o.label;
      f.confidence = 0.8;
      f.centre = centre + Vector3(0.004, 0, 0);
      f.extent = o.extent + Vector3(0.003, 0.003, 0);
      f.top = centre.z() + 0.5 * o.extent.z();
      f.X_BaseModel = o.X_BaseObject;
      for (int k = 0; k < 24; ++k) {
        const double a = k * 15 * kDeg;
        f.points.push_back(centre + Vector3(0.021 * std::cos(a), 0.021 * std::sin(a), 0));
      }
      r.objects.push_back(f);
    }
    r.values["descents"] = descent;
    r.values["bottom_z"] = call.region_min.z();
    r.values["false_bottoms"] = static_cast<double>(r.objects.size());
    r.values["inner_detections"] = 0;
    r.values["objects"] = static_cast<double>(r.objects.size());
    r.scan.push_back({call.region_min, 0, 7});
    return r;
  }

 private:
  Isometry3 X_raw() const { return E_ * X_true_; }
  std::string scene_;
  uint32_t seed_ = 0, trial_ = 0, collisions_ = 0;
  StampNs stamp_ = 1000;
  std::vector<Vector3> cubes_ = {{0.45, -0.20, 0.0125}, {0.60, 0.15, 0.0125}, {0.70, -0.05, 0.0125}};
  Isometry3 X_true_ = make_pose_rpy(Vector3(1.25, 0.0, 0.65), -2.2, 0.0, 1.57);
  Isometry3 E_ = make_pose_rpy(Vector3(0.02, -0.015, 0.01), 0.02, -0.01, 0.03);
};

pb::OccludedSearchExperiment settings(const std::vector<std::pair<std::string, std::vector<uint32_t>>>& scenes) {
  pb::OccludedSearchExperiment e;
  e.set_calibrate_first(false);
  for (const auto& [name, seeds] : scenes) {
    auto* s = e.add_scenes();
    s->set_scene(name);
    for (uint32_t seed : seeds) s->add_seeds(seed);
  }
  return e;
}

std::string temp_dir(const std::string& name) {
  const std::string dir = std::string(::testing::TempDir()) + "/occluded_" + name + "_" + std::to_string(getpid());
  make_dirs(dir);
  return dir;
}

DurableStore fresh_store(const std::string& name) {
  const DurableStore store(temp_dir(name) + "/state.textproto");
  store.remove();
  return store;
}

FoundObject report_at(const Vector3& centre, const std::string& label = "salt_shaker") {
  FoundObject f;
  f.label = label;
  f.centre = centre;
  f.extent = kShakerExtent;
  return f;
}

TEST(OccludedScoring, TheTrueCentreIsTheObjectsAxisAtHalfItsHeightAndTheBasketIsNoTarget) {
  BasketLab lab;
  const GroundTruth truth = lab.ground_truth(0);
  const auto targets = true_targets(truth, pb::OccludedSearchExperiment());
  ASSERT_EQ(targets.size(), 1u);
  EXPECT_EQ(targets[0].label, "salt_shaker");
  const Vector3 bottom = lab.inside[0].X_BaseObject.translation();
  EXPECT_LT((targets[0].centre - (bottom + Vector3(0, 0, 0.04))).norm(), 1e-12);
  EXPECT_LT((targets[0].extent - kShakerExtent).norm(), 1e-12) << "a cylinder's extent does not turn with its yaw";
  const Vector3 box = extent_in_base(Vector3(0.10, 0.02, 0.05), pose_at(Vector3::Zero(), 90 * kDeg));
  EXPECT_NEAR(box.x(), 0.02, 1e-12);
  EXPECT_NEAR(box.y(), 0.10, 1e-12);
}

TEST(OccludedScoring, FoundOnlyWithinTwoCentimetresAndFarReportsAreFalseDetections) {
  const std::vector<TrueTarget> targets = {{"salt_shaker", "salt_shaker", Vector3(0.6, 0.05, 0.045), kShakerExtent}};
  const pb::OccludedSearchExperiment e;
  pb::OccludedSearchRecord near, off, far;
  score_findings(targets, {report_at(Vector3(0.6 + 0.015, 0.05, 0.045))}, e, &near);
  EXPECT_TRUE(near.targets(0).found());
  EXPECT_NEAR(near.targets(0).position_error_cm(), 1.5, 1e-9);
  EXPECT_TRUE(near.targets(0).label_correct());
  EXPECT_EQ(near.false_detections(), 0u);

  score_findings(targets, {report_at(Vector3(0.6, 0.05 + 0.018, 0.045 + 0.015), "005_tomato_soup_can")}, e, &off);
  EXPECT_FALSE(off.targets(0).found()) << "2.3 cm off in 3D, though 1.8 cm in the plane";
  EXPECT_NEAR(off.targets(0).position_error_xy_cm(), 1.8, 1e-9);
  EXPECT_EQ(off.targets(0).finding(), 0) << "matched all the same: its error counts";
  EXPECT_FALSE(off.targets(0).label_correct());
  EXPECT_EQ(off.false_detections(), 0u) << "something is there";

  score_findings(targets, {report_at(Vector3(0.52, 0.0, 0.045))}, e, &far);
  EXPECT_FALSE(far.targets(0).found());
  EXPECT_EQ(far.targets(0).finding(), -1);
  EXPECT_EQ(far.false_detections(), 1u);
  EXPECT_TRUE(far.findings(0).false_detection());
}

TEST(OccludedScoring, TwoReportsOfOneObjectAreOneFindAndOneFalseDetection) {
  const std::vector<TrueTarget> targets = {{"salt_shaker", "salt_shaker", Vector3(0.6, 0.05, 0.045), kShakerExtent}};
  pb::OccludedSearchRecord record;
  score_findings(targets, {report_at(Vector3(0.61, 0.05, 0.045)), report_at(Vector3(0.603, 0.05, 0.045))},
                 pb::OccludedSearchExperiment(), &record);
  EXPECT_EQ(record.targets(0).finding(), 1) << "the nearer report is the match";
  EXPECT_TRUE(record.targets(0).found());
  EXPECT_EQ(record.false_detections(), 1u);
  EXPECT_EQ(record.findings(1).matched_id(), "salt_shaker");
}

TEST(OccludedScoring, DescentsAreReadInOrderWithTheirKinds) {
  BehaviourReply r;
  r.points["descent_001"] = Vector3(0.2, 0, 0.1);
  r.points["descent_000"] = Vector3(0.1, 0, 0.005);
  r.points["descent_003"] = Vector3(0.4, 0, 0.005);  // after a gap: not a descent of this list
  r.points["handle"] = Vector3::Zero();
  r.values["descent_001_kind"] = 1;
  const auto descents = descents_of(r);
  ASSERT_EQ(descents.size(), 2u);
  EXPECT_DOUBLE_EQ(descents[0].x(), 0.1);
  EXPECT_EQ(descents[0].kind(), 0u);
  EXPECT_EQ(descents[1].kind(), 1u);
}

TEST(OccludedVision, TheContainerIsTheLabelledClusterElseTheLargestOfContainerSize) {
  VisionFrame frame;
  VisionFrame::Object big{1, "unknown", Vector3::Zero(), Vector3::Zero()};
  big.box_center = Vector3(0.6, 0.0, 0.07);
  big.extent = Vector3(0.3, 0.25, 0.14);
  VisionFrame::Object table_edge{2, "unknown", Vector3::Zero(), Vector3::Zero()};
  table_edge.box_center = Vector3(0.3, 0.0, 0.0);
  table_edge.extent = Vector3(0.9, 0.05, 0.01);  // too long, too narrow
  VisionFrame::Object basket{3, "basket", Vector3::Zero(), Vector3::Zero()};
  basket.box_center = Vector3(0.5, 0.1, 0.07);
  basket.extent = Vector3(0.2, 0.15, 0.14);
  frame.objects = {big, table_edge, basket};
  VisionFrame next = frame;
  next.objects[0].box_center.x() += 0.002;
  pb::OccludedSearchExperiment e;
  const auto unlabelled = vision_container({frame, next}, TablePlane(0, 0, 1, -0.01), e);
  ASSERT_TRUE(unlabelled.seen);
  EXPECT_EQ(unlabelled.frames, 2u);
  EXPECT_NEAR(unlabelled.outer.min.x(), 0.451, 1e-12) << "the largest footprint of container size, averaged";
  EXPECT_NEAR(unlabelled.table_z, 0.01, 1e-12);
  e.add_container_labels("basket");
  const auto labelled = vision_container({frame}, std::nullopt, e);
  EXPECT_NEAR(labelled.outer.min.x(), 0.4, 1e-12) << "the cluster labelled as a container";
  EXPECT_FALSE(vision_container({VisionFrame()}, std::nullopt, e).seen);

  const SearchRegion region = region_from_vision(labelled, e);
  EXPECT_NEAR(region.min.x(), 0.4 + 0.015, 1e-12) << "in by the wall (5 mm) and the margin (1 cm)";
  EXPECT_NEAR(region.max.y(), 0.175 - 0.015, 1e-12);
  EXPECT_NEAR(region.min.z(), 0.005, 1e-12) << "the floor's top: the table (no plane: 0) and the floor";
  EXPECT_NEAR(region.max.z(), 0.14, 1e-12) << "the rim";
  VisionContainer tiny = labelled;
  tiny.outer.max.x() = tiny.outer.min.x() + 0.02;
  EXPECT_THROW(region_from_vision(tiny, e), LabError);
}

TEST(OccludedSearch, FindsTheShakerInsideTheRegionVisionGives) {
  BasketLab lab;
  const auto e = settings({{"basket", {1, 2, 3}}});
  const std::string dir = temp_dir("found");
  const auto report = run_occluded_search(lab, e, pb::SceneCalibrationExperiment(), fresh_store("found"), dir);
  EXPECT_EQ(lab.searches, 3);
  EXPECT_EQ(lab.resets, 3);
  ASSERT_EQ(report.records_size(), 3);
  ASSERT_EQ(lab.calls.size(), 3u);
  // The region: vision's box (3 mm, -2 mm off the truth), in by 1.5 cm; from the floor's top to
  // the rim (1 mm high, as vision saw it).
  const BehaviourCall& call = lab.calls[0];
  EXPECT_NEAR(call.region_min.x(), 0.59 - 0.11 + 0.003 + 0.015, 1e-9);
  EXPECT_NEAR(call.region_max.y(), 0.05 + 0.09 - 0.002 - 0.015, 1e-9);
  EXPECT_NEAR(call.region_min.z(), 0.005, 1e-9);
  EXPECT_NEAR(call.region_max.z(), 0.141, 1e-9);
  EXPECT_EQ(call.parameters.at("floor_known"), 1.0);
  EXPECT_EQ(call.parameters.count("spacing"), 0u) << "0 in the config: the behaviour's default";
  for (const auto& r : report.records()) {
    EXPECT_TRUE(r.failure().empty()) << r.failure();
    EXPECT_EQ(r.region_source(), "vision");
    EXPECT_NEAR(r.region_error_cm(), 0.3, 1e-6) << "the largest face's error: vision's 3 mm in x";
    ASSERT_EQ(r.targets_size(), 1);
    EXPECT_TRUE(r.targets(0).found());
    EXPECT_NEAR(r.targets(0).position_error_cm(), 0.4, 1e-6);
    EXPECT_NEAR(r.targets(0).extent_error_cm(), 0.3, 1e-6);
    EXPECT_EQ(r.false_detections(), 0u);
    EXPECT_EQ(r.descents(), 3u);
    ASSERT_EQ(r.descent_points_size(), 3);
    EXPECT_EQ(r.descent_points(1).kind(), 1u);
    EXPECT_EQ(r.false_bottoms(), 1u);
    EXPECT_NEAR(r.true_floor_z(), 0.005, 1e-12);
    EXPECT_NEAR(r.bottom_z(), 0.005, 1e-9);
    EXPECT_EQ(r.objects_disturbed(), 0u);
    EXPECT_TRUE(std::ifstream(r.png()).good()) << r.png();
  }
  ASSERT_EQ(report.rows_size(), 2);
  EXPECT_EQ(report.rows(0).scene(), "all");
  EXPECT_EQ(report.rows(1).scene(), "basket");
  EXPECT_EQ(report.rows(0).found(), 3u);
  EXPECT_DOUBLE_EQ(report.rows(0).found_percent(), 100.0);
  EXPECT_NEAR(report.rows(0).position_error_mean_cm(), 0.4, 1e-6);
  EXPECT_EQ(report.rows(0).recognised(), 3u);
  EXPECT_DOUBLE_EQ(report.rows(0).descents_mean(), 3.0);
  const std::string table = format_occluded_table(report);
  EXPECT_NE(table.find("basket"), std::string::npos) << table;
  EXPECT_EQ(table.find("FAILED"), std::string::npos) << table;
  // The JSON report as the other reports: snake_case names, counts as numbers.
  write_json(report, dir + "/occluded_search.json");
  std::ifstream in(dir + "/occluded_search.json");
  const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("\"searches\": 3"), std::string::npos) << json.substr(0, 400);
  EXPECT_NE(json.find("\"found_percent\": 100"), std::string::npos);
  EXPECT_NE(json.find("\"descent_points\""), std::string::npos);
}

TEST(OccludedSearch, ScenesMakeRowsAndRecognitionCountsAmongTheCandidates) {
  BasketLab lab;
  lab.search = [&lab](const BehaviourCall& c) {
    BehaviourReply r = lab.fingers(c);
    for (auto& o : r.objects) {
      if (o.label == "005_tomato_soup_can" && c.region_min.x() > 0) o.label = "unknown";  // not recognised
    }
    return r;
  };
  const auto e = settings({{"basket", {1}}, {"basket_two", {1}}, {"basket_empty", {1}}, {"basket_soup_can", {1}}});
  const std::string dir = temp_dir("rows");
  const auto report = run_occluded_search(lab, e, pb::SceneCalibrationExperiment(), fresh_store("rows"), dir);
  ASSERT_EQ(report.rows_size(), 5);
  EXPECT_EQ(report.rows(0).objects(), 4u);
  EXPECT_EQ(report.rows(0).found(), 4u);
  EXPECT_EQ(report.rows(0).recognition_candidates(), 4u);
  EXPECT_EQ(report.rows(0).recognised(), 2u) << "the two soup cans came back unknown";
  EXPECT_DOUBLE_EQ(report.rows(0).recognition_percent(), 50.0);
  EXPECT_EQ(report.rows(2).scene(), "basket_two");
  EXPECT_EQ(report.rows(2).objects(), 2u);
  EXPECT_EQ(report.rows(3).scene(), "basket_empty");
  EXPECT_EQ(report.rows(3).objects(), 0u);
  EXPECT_EQ(report.rows(3).false_detections(), 0u);
  EXPECT_DOUBLE_EQ(report.rows(3).found_percent(), 0.0) << "nothing to find";
  // What the console shows at the end of the main job.
  const std::string table = format_occluded_table(report);
  std::cout << table;
  EXPECT_NE(table.find("within 2.0 cm"), std::string::npos) << table;
  EXPECT_NE(table.find("basket_empty                1       0     0        -"), std::string::npos)
      << "no found rate where there is nothing to find\n"
      << table;
  draw_occluded_search(report.records(1), {}, dir + "/two.png");
  EXPECT_TRUE(std::ifstream(dir + "/two.png").good());
}

TEST(OccludedSearch, AnObjectReportedInTheEmptyBasketIsAFalseDetection) {
  BasketLab lab;
  lab.search = [&lab](const BehaviourCall& c) {
    BehaviourReply r = lab.fingers(c);
    r.objects.push_back(report_at(Vector3(0.6, 0.05, 0.045)));  // a phantom on the floor
    return r;
  };
  const auto report = run_occluded_search(lab, settings({{"basket_empty", {1}}}), pb::SceneCalibrationExperiment(),
                                          fresh_store("empty"), temp_dir("empty"));
  ASSERT_EQ(report.records_size(), 1);
  EXPECT_EQ(report.records(0).targets_size(), 0);
  EXPECT_EQ(report.records(0).false_detections(), 1u);
  EXPECT_TRUE(report.records(0).findings(0).false_detection());
  EXPECT_EQ(report.rows(0).false_detections(), 1u);
  EXPECT_EQ(report.rows(1).false_detections(), 1u);
}

TEST(OccludedSearch, ASearchThatTimesOutIsTriedAgainThenRecordedAsFailedWithItsObjectsMissed) {
  BasketLab lab;
  lab.search = [](const BehaviourCall&) {
    BehaviourReply r;
    r.status = BehaviourReply::Status::kTimedOut;
    r.message = "no result within 900 s";
    return r;
  };
  pb::SceneCalibrationExperiment poses;
  poses.set_seed_attempts(2);
  const auto report =
      run_occluded_search(lab, settings({{"basket", {1, 2}}}), poses, fresh_store("timeout"), temp_dir("timeout"));
  EXPECT_EQ(lab.searches, 4) << "two tries of each search";
  EXPECT_EQ(lab.resets, 4) << "each try from its scene's reset";
  EXPECT_EQ(report.searches(), 2u) << "failed searches stay in the count";
  EXPECT_EQ(report.failed_searches(), 2u);
  ASSERT_EQ(report.records_size(), 2);
  EXPECT_NE(report.records(0).failure().find("timed out"), std::string::npos) << report.records(0).failure();
  EXPECT_EQ(report.records(0).attempts(), 2u);
  EXPECT_EQ(report.rows(0).objects(), 2u) << "the shakers the failed tries searched for";
  EXPECT_EQ(report.rows(0).found(), 0u);
  EXPECT_NE(format_occluded_table(report).find("2 FAILED"), std::string::npos);
}

TEST(OccludedSearch, AFailedTryThenASuccessfulOneCountsTheSuccess) {
  BasketLab lab;
  lab.search = [&lab](const BehaviourCall& c) {
    if (lab.searches == 1) {
      BehaviourReply r;
      r.status = BehaviourReply::Status::kFailed;
      r.message = "contact on the way down";
      return r;
    }
    return lab.fingers(c);
  };
  const auto report = run_occluded_search(lab, settings({{"basket", {1}}}), pb::SceneCalibrationExperiment(),
                                          fresh_store("retry"), temp_dir("retry"));
  EXPECT_EQ(lab.searches, 2);
  ASSERT_EQ(report.records_size(), 1);
  EXPECT_TRUE(report.records(0).failure().empty());
  EXPECT_EQ(report.records(0).attempts(), 2u);
  EXPECT_EQ(report.rows(0).found(), 1u);
  EXPECT_NE(std::find(lab.phases.begin(), lab.phases.end(), "retry"), lab.phases.end());
}

TEST(OccludedSearch, VisionWithoutTheContainerFailsTheTry) {
  BasketLab lab;
  lab.container_visible = false;
  pb::SceneCalibrationExperiment poses;
  poses.set_seed_attempts(1);
  const auto report =
      run_occluded_search(lab, settings({{"basket", {1}}}), poses, fresh_store("unseen"), temp_dir("unseen"));
  EXPECT_EQ(lab.searches, 0) << "no region, no search";
  EXPECT_EQ(report.failed_searches(), 1u);
  EXPECT_NE(report.records(0).failure().find("container"), std::string::npos);
}

TEST(OccludedSearch, TheRegionComesFromTheConfigWhenTheSceneSaysSo) {
  BasketLab lab;
  auto e = settings({{"basket", {1}}});
  auto* scene = e.mutable_scenes(0);
  scene->set_region_source(pb::OccludedScene::CONFIG);
  scene->mutable_region_min()->set_x(0.50);
  scene->mutable_region_min()->set_y(-0.02);
  scene->mutable_region_min()->set_z(0.005);
  scene->mutable_region_max()->set_x(0.68);
  scene->mutable_region_max()->set_y(0.12);
  scene->mutable_region_max()->set_z(0.14);
  e.set_floor_known(false);
  e.set_spacing(0.015);
  const auto report =
      run_occluded_search(lab, e, pb::SceneCalibrationExperiment(), fresh_store("config"), temp_dir("config"));
  EXPECT_EQ(lab.vision_calls, 0);
  ASSERT_EQ(lab.calls.size(), 1u);
  EXPECT_DOUBLE_EQ(lab.calls[0].region_min.x(), 0.50);
  EXPECT_DOUBLE_EQ(lab.calls[0].region_max.y(), 0.12);
  EXPECT_EQ(lab.calls[0].parameters.at("floor_known"), 0.0);
  EXPECT_DOUBLE_EQ(lab.calls[0].parameters.at("spacing"), 0.015);
  EXPECT_EQ(report.records(0).region_source(), "config");
  EXPECT_TRUE(report.records(0).targets(0).found());
}

TEST(OccludedSearch, AnObjectTheSearchPushesIsDisturbed) {
  BasketLab lab;
  lab.search = [&lab](const BehaviourCall& c) {
    BehaviourReply r = lab.fingers(c);
    lab.push("salt_shaker", Vector3(0.004, 0, 0));
    return r;
  };
  const auto report = run_occluded_search(lab, settings({{"basket", {1}}}), pb::SceneCalibrationExperiment(),
                                          fresh_store("pushed"), temp_dir("pushed"));
  EXPECT_TRUE(report.records(0).targets(0).disturbed());
  EXPECT_EQ(report.rows(0).objects_disturbed(), 1u);
  EXPECT_TRUE(report.records(0).targets(0).found()) << "scored against where it stood before the search";
}

TEST(OccludedSearch, ARestartGoesOnWithTheSearchItWasOnAndKeepsTheFinishedOnes) {
  const auto e = settings({{"basket", {1, 2}}, {"basket_empty", {1}}});
  const pb::SceneCalibrationExperiment poses;
  const DurableStore store = fresh_store("resume");
  const std::string dir = temp_dir("resume");
  {
    BasketLab first;
    first.search = [&first](const BehaviourCall& c) {
      if (first.searches == 2) throw LabStopped();  // the coordinator stops during the second search
      return first.fingers(c);
    };
    EXPECT_THROW(run_occluded_search(first, e, poses, store, dir), LabStopped);
  }
  BasketLab second;
  const auto report = run_occluded_search(second, e, poses, store, dir);
  EXPECT_EQ(second.searches, 2) << "basket seed 2 again, then basket_empty";
  ASSERT_EQ(second.scenes.size(), 2u);
  EXPECT_EQ(second.scenes[0], "basket");
  ASSERT_EQ(report.records_size(), 3);
  EXPECT_TRUE(report.records(0).carried_over());
  EXPECT_FALSE(report.records(1).carried_over());
  EXPECT_EQ(report.records(1).seed(), 2u);
  EXPECT_EQ(report.records(1).attempts(), 2u) << "the try the stop cut short counts";
  EXPECT_EQ(report.records(2).scene(), "basket_empty");
  EXPECT_EQ(report.rows(0).found(), 2u);
}

TEST(OccludedSearch, CalibratesOnTheCubesOnceBeforeTheFirstSearch) {
  auto e = settings({{"basket", {1, 2}}});
  e.set_calibrate_first(true);
  pb::SceneCalibrationExperiment poses;
  poses.set_cubes_to_verify(2);
  poses.set_vision_frames(1);
  const DurableStore store = fresh_store("calibrate");
  const std::string dir = temp_dir("calibrate");
  {
    BasketLab first;
    first.search = [](const BehaviourCall&) -> BehaviourReply { throw LabStopped(); };
    EXPECT_THROW(run_occluded_search(first, e, poses, store, dir), LabStopped);
    ASSERT_GE(first.scenes.size(), 2u);
    EXPECT_EQ(first.scenes[0], "cubes");
    EXPECT_EQ(first.calibration_pairs, 2);
  }
  BasketLab second;
  const auto report = run_occluded_search(second, e, poses, store, dir);
  EXPECT_EQ(second.calibration_pairs, 0) << "calibrated before the restart";
  ASSERT_TRUE(report.has_calibration());
  EXPECT_TRUE(report.calibration().failure().empty()) << report.calibration().failure();
  EXPECT_GT(report.calibration().offset_before_cm(), 1.0);
  EXPECT_LT(report.calibration().offset_after_cm(), 0.01);
  EXPECT_EQ(report.rows(0).found(), 2u);
}

}  // namespace
}  // namespace proxfusion::coordinator
