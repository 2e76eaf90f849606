// Touch recognition on synthetic finger clouds: the candidates' true meshes (the YCB meshes, the
// simulator's shaker cylinder) ray-cast the way the fingers sense, fingertips coming down on the
// top and inner sensors looking sideways at one or two sides, with 2 mm Gaussian noise, at
// seeded random x, y and yaw on a support plane; matched against the shipped model library.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <random>

#include "proxfusion/perception/model_library.h"
#include "proxfusion/perception/pipeline.h"
#include "proxfusion/perception/touch_recognition.h"
#include "support/finger_cloud.h"
#include "support/synthetic_scene.h"

namespace proxfusion::perception {
namespace {

const std::vector<std::string> kCandidates = {"salt_shaker", "005_tomato_soup_can", "025_mug"};

std::shared_ptr<const ModelLibrary> shipped_library() {
  static const auto lib = std::make_shared<const ModelLibrary>(load_library(PERCEPTION_MODELS_FILE));
  return lib;
}

std::shared_ptr<const mesh::TriangleMesh> ycb_mesh(const std::string& folder, const std::string& file) {
  return std::make_shared<const mesh::TriangleMesh>(
      mesh::load_obj(std::string(PROXFUSION_SHARED_DATA_DIR) + "/ycb/" + folder + "/" + file));
}

// The true shape of each candidate, in its model frame (bottom centre, z up).
const mesh::MeshBvh& true_shape(const std::string& name) {
  static const std::map<std::string, std::shared_ptr<mesh::MeshBvh>> shapes = [] {
    std::map<std::string, std::shared_ptr<mesh::MeshBvh>> m;
    // deploy/scenes/basket.textproto: radius 0.02, height 0.08, the scene schema's 32 segments.
    m["salt_shaker"] = std::make_shared<mesh::MeshBvh>(
        std::make_shared<const mesh::TriangleMesh>(mesh::make_cylinder(0.02, 0.08, 32)));
    m["005_tomato_soup_can"] =
        std::make_shared<mesh::MeshBvh>(ycb_mesh("005_tomato_soup_can", "tomato_soup_can_visual.obj"));
    m["025_mug"] = std::make_shared<mesh::MeshBvh>(ycb_mesh("025_mug", "mug_visual.obj"));
    // Not in the library: a 6 cm cube.
    m["box_6cm"] = std::make_shared<mesh::MeshBvh>(
        std::make_shared<const mesh::TriangleMesh>(mesh::make_box(Vector3(0.06, 0.06, 0.06))));
    return m;
  }();
  return *shapes.at(name);
}

using testing::finger_cloud;
using testing::FingerCloud;
using CloudShape = testing::FingerCloudShape;

FingerCloud finger_cloud(const mesh::MeshBvh& shape, int count, std::mt19937_64& rng) {
  CloudShape how;
  how.count = count;
  return testing::finger_cloud(shape, how, rng);
}

double origin_error(const TouchMatch& match, const FingerCloud& cloud) {
  return (match.X_BaseModel.translation() - cloud.X_BaseModel.translation()).norm();
}

struct Tally {
  int right = 0, total = 0, within_1cm = 0;
  double error_sum = 0, error_max = 0, ms_sum = 0, ms_max = 0, confidence_sum = 0, cost_sum = 0;
};

// Recognises `clouds` clouds of `truth` shaped like `how` (sizes cycling through 40, 80, 150, 300
// points).
Tally run(const std::string& truth, int clouds, const std::vector<std::string>& candidates, uint64_t seed,
          const TouchRecognizer* recognizer = nullptr, CloudShape how = {},
          const TouchRecognitionSettings& settings = {}) {
  std::mt19937_64 rng(seed);
  const int sizes[] = {40, 80, 150, 300};
  const ModelLibrary& library = *shipped_library();  // loaded before the clock starts
  Tally t;
  for (int i = 0; i < clouds; ++i) {
    how.count = sizes[i % 4];
    const FingerCloud cloud = finger_cloud(true_shape(truth), how, rng);
    const auto start = std::chrono::steady_clock::now();
    const std::vector<TouchMatch> matches =
        recognizer ? recognizer->recognize(candidates, cloud.points, cloud.support_z)
                   : recognize_from_touch(library, candidates, cloud.points, cloud.support_z, settings);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    t.ms_sum += ms;
    t.ms_max = std::max(t.ms_max, ms);
    ++t.total;
    if (matches.front().label != truth) {
      std::printf("  %s cloud %d (%zu points): labelled %s (%.2f, cost %.2f) vs %s cost %.2f\n", truth.c_str(), i,
                  cloud.points.size(), matches.front().label.c_str(), matches.front().confidence, matches.front().cost,
                  truth.c_str(), std::find_if(matches.begin(), matches.end(), [&](const TouchMatch& m) {
                                   return m.label == truth;
                                 })->cost);
      continue;
    }
    ++t.right;
    t.confidence_sum += matches.front().confidence;
    t.cost_sum += matches.front().cost;
    const double error = origin_error(matches.front(), cloud);
    t.error_sum += error;
    t.error_max = std::max(t.error_max, error);
    t.within_1cm += error < 0.01 ? 1 : 0;
  }
  std::printf(
      "%-20s %d/%d right (mean confidence %.2f, cost %.2f), origin error mean %.1f mm max %.1f mm (%d within "
      "1 cm), %.1f ms per cloud (max %.1f)\n",
      truth.c_str(), t.right, t.total, t.right ? t.confidence_sum / t.right : 0.0, t.right ? t.cost_sum / t.right : 0.0,
      t.right ? 1e3 * t.error_sum / t.right : 0.0, 1e3 * t.error_max, t.within_1cm, t.ms_sum / t.total, t.ms_max);
  return t;
}

TEST(TouchRecognition, EachOfTheThreeCandidatesIsLabelledAndPlacedFromSparseFingerClouds) {
  for (const std::string& truth : kCandidates) {
    const Tally t = run(truth, 50, kCandidates, 42);
    EXPECT_GE(t.right, 45) << truth;                // >= 90 %
    EXPECT_GE(t.within_1cm, t.right - 1) << truth;  // the model origin within 1 cm
    EXPECT_LT(t.error_sum / std::max(1, t.right), 0.005) << truth;
  }
}

TEST(TouchRecognition, MostlySideAndNoisierCloudsAreStillLabelled) {
  CloudShape how;
  how.top_fraction = 0.2;
  how.noise_m = 0.003;
  for (const std::string& truth : kCandidates) {
    const Tally t = run(truth, 20, kCandidates, 21, nullptr, how);
    EXPECT_GE(t.right, 18) << truth;
    EXPECT_GE(t.within_1cm, t.right - 1) << truth;
  }
}

TEST(TouchRecognition, WithEveryTouchModelOfTheLibraryAsCandidatesTheThreeAreStillLabelled) {
  const TouchRecognizer recognizer(shipped_library());
  for (const std::string& truth : kCandidates) {
    const Tally t = run(truth, 20, {}, 7, &recognizer);
    EXPECT_GE(t.right, 17) << truth;
  }
}

TEST(TouchRecognition, TheRecognizerAndTheOneShotFunctionAgree) {
  const TouchRecognizer recognizer(shipped_library());
  std::mt19937_64 rng(3);
  const FingerCloud cloud = finger_cloud(true_shape("025_mug"), 120, rng);
  const auto a = recognizer.recognize(kCandidates, cloud.points, cloud.support_z);
  const auto b = recognize_from_touch(*shipped_library(), kCandidates, cloud.points, cloud.support_z);
  ASSERT_EQ(a.size(), 3u);
  ASSERT_EQ(b.size(), 3u);
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].label, b[i].label);
    EXPECT_DOUBLE_EQ(a[i].cost, b[i].cost);
    EXPECT_TRUE(a[i].X_BaseModel.isApprox(b[i].X_BaseModel));
    if (i > 0) {
      EXPECT_LE(a[i - 1].cost, a[i].cost);  // best first
    }
    sum += a[i].confidence;
  }
  EXPECT_NEAR(sum, 1.0, 1e-9);
}

TEST(TouchRecognition, TheRoundModelsAreFoundSymmetricAndTheMugIsNot) {
  std::mt19937_64 rng(5);
  for (const std::string& truth : kCandidates) {
    const FingerCloud cloud = finger_cloud(true_shape(truth), 150, rng);
    for (const TouchMatch& m : recognize_from_touch(*shipped_library(), kCandidates, cloud.points, cloud.support_z)) {
      EXPECT_EQ(m.symmetric, m.label != "025_mug") << m.label;
    }
  }
}

TEST(TouchRecognition, TheMugsYawIsFoundInMostCloudsOf300Points) {
  // Only the handle fixes the yaw: most of these clouds have points on it (tops do, sides seen
  // from the handle's side do), not all.
  std::mt19937_64 rng(11);
  int close = 0, total = 0;
  for (int i = 0; i < 20; ++i) {
    const FingerCloud cloud = finger_cloud(true_shape("025_mug"), 300, rng);
    const auto matches = recognize_from_touch(*shipped_library(), kCandidates, cloud.points, cloud.support_z);
    ASSERT_EQ(matches.front().label, "025_mug");
    const double error = rotation_angle_between(matches.front().X_BaseModel.linear(), cloud.X_BaseModel.linear());
    close += error < 20 * M_PI / 180 ? 1 : 0;
    ++total;
  }
  std::printf("mug yaw within 20 deg in %d of %d clouds of 300 points\n", close, total);
  EXPECT_GE(close, total * 3 / 4);
}

TEST(TouchRecognition, AModelTallerOrWiderThanTheObjectIsPenalisedForWhereNothingWasSensed) {
  std::mt19937_64 rng(9);
  const FingerCloud cloud = finger_cloud(true_shape("salt_shaker"), 150, rng);
  const auto matches = recognize_from_touch(*shipped_library(), kCandidates, cloud.points, cloud.support_z);
  const auto find = [&](const std::string& label) {
    return *std::find_if(matches.begin(), matches.end(), [&](const TouchMatch& m) { return m.label == label; });
  };
  const TouchMatch shaker = find("salt_shaker"), can = find("005_tomato_soup_can"), mug = find("025_mug");
  EXPECT_NEAR(shaker.top_error_m, 0.0, 0.003);
  EXPECT_NEAR(can.top_error_m, 0.1016 - 0.08, 0.004);  // the YCB can is 10.2 cm tall
  EXPECT_GT(shaker.coverage, 0.9);
  EXPECT_LT(can.coverage, shaker.coverage - 0.2);  // the can's larger top sticks out beyond the points
  EXPECT_LT(shaker.inside_fraction, 0.02);
  EXPECT_GT(mug.cost, shaker.cost + 3);
  EXPECT_GT(can.cost, shaker.cost + 3);
  EXPECT_LT(shaker.rms_m, 0.003);
  EXPECT_GT(shaker.inlier_fraction, 0.9);
}

// The shaker and two cylinders that explain some of its clouds as well as it does: one as wide and
// 4 cm taller, one as tall and twice as wide.
std::shared_ptr<const ModelLibrary> cylinder_library() {
  static const auto lib = [] {
    auto library = std::make_shared<ModelLibrary>();
    const ViewOptions views;  // all round, from 30 and 50 deg above: no bottom, as in the shipped library
    library->models.push_back(build_mesh_model("shaker", mesh::make_cylinder(0.02, 0.08, 32), views, *library, false));
    library->models.push_back(build_mesh_model("tall", mesh::make_cylinder(0.02, 0.12, 32), views, *library, false));
    library->models.push_back(build_mesh_model("wide", mesh::make_cylinder(0.04, 0.08, 32), views, *library, false));
    return library;
  }();
  return lib;
}

// Over 20 shaker clouds shaped like `how`: how often the shaker costs less than `other`, and the
// mean cost difference (other - shaker).
std::pair<int, double> shaker_against(const std::string& other, const CloudShape& how,
                                      const TouchRecognitionSettings& settings) {
  std::mt19937_64 rng(17);
  int wins = 0;
  double gap = 0;
  const int sizes[] = {40, 80, 150, 300};
  for (int i = 0; i < 20; ++i) {
    CloudShape shape = how;
    shape.count = sizes[i % 4];
    const FingerCloud cloud = finger_cloud(true_shape("salt_shaker"), shape, rng);
    const auto matches =
        recognize_from_touch(*cylinder_library(), {"shaker", other}, cloud.points, cloud.support_z, settings);
    const double shaker = matches[0].label == "shaker" ? matches[0].cost : matches[1].cost;
    const double rival = matches[0].label == "shaker" ? matches[1].cost : matches[0].cost;
    wins += shaker < rival ? 1 : 0;
    gap += (rival - shaker) / 20;
  }
  return {wins, gap};
}

TEST(TouchRecognition, FreeSpaceTellsTheShakerFromCylindersThatFitItsPointsAsWell) {
  // Sides only: a taller cylinder of the same radius fits every point; only its top, far above
  // the highest point, tells it apart.
  CloudShape sides;
  sides.top_fraction = 0;
  const auto [tall_wins, tall_gap] = shaker_against("tall", sides, {});
  TouchRecognitionSettings no_height;
  no_height.height_weight = 0;
  const auto [tall_wins_blind, tall_gap_blind] = shaker_against("tall", sides, no_height);
  // Top only: a wider cylinder of the same height has all the points on its top; only the part
  // of its top far from any point tells it apart.
  CloudShape top;
  top.top_fraction = 1;
  const auto [wide_wins, wide_gap] = shaker_against("wide", top, {});
  TouchRecognitionSettings no_coverage;
  no_coverage.coverage_weight = 0;
  const auto [wide_wins_blind, wide_gap_blind] = shaker_against("wide", top, no_coverage);
  std::printf(
      "shaker vs taller: %d/20 (cost gap %.2f), without the height term %d/20 (%.2f); vs wider: %d/20 (%.2f), "
      "without the coverage term %d/20 (%.2f)\n",
      tall_wins, tall_gap, tall_wins_blind, tall_gap_blind, wide_wins, wide_gap, wide_wins_blind, wide_gap_blind);
  EXPECT_GE(tall_wins, 19);
  EXPECT_GT(tall_gap, 5.0);
  EXPECT_LT(std::abs(tall_gap_blind), 0.3);  // the residuals alone cannot tell them apart
  EXPECT_GE(wide_wins, 19);
  EXPECT_GT(wide_gap, 0.5);
  EXPECT_LT(std::abs(wide_gap_blind), 0.3);
}

TEST(TouchRecognition, AShapeOutsideTheLibraryGetsALowConfidenceAndAPoorCost) {
  std::mt19937_64 rng(13);
  const int sizes[] = {40, 80, 150, 300};
  double confidence_sum = 0, cost_min = 1e9;
  const int clouds = 20;
  for (int i = 0; i < clouds; ++i) {
    const FingerCloud cloud = finger_cloud(true_shape("box_6cm"), sizes[i % 4], rng);
    const auto matches = recognize_from_touch(*shipped_library(), kCandidates, cloud.points, cloud.support_z);
    confidence_sum += matches.front().confidence;
    cost_min = std::min(cost_min, matches.front().cost);
  }
  std::printf("6 cm box: best confidence mean %.2f, best cost at least %.1f\n", confidence_sum / clouds, cost_min);
  EXPECT_LT(confidence_sum / clouds, 0.7);
  EXPECT_GT(cost_min, 2 * TouchRecognitionSettings{}.good_fit_cost);
}

std::string error_of(const std::function<void()>& call) {
  try {
    call();
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "(no error)";
}

TEST(TouchRecognition, BadInputIsAClearError) {
  const ModelLibrary& library = *shipped_library();
  std::mt19937_64 rng(1);
  const FingerCloud cloud = finger_cloud(true_shape("salt_shaker"), 40, rng);
  std::vector<Vector3> nine(cloud.points.begin(), cloud.points.begin() + 9);
  EXPECT_NE(error_of([&] {
              recognize_from_touch(library, kCandidates, nine, cloud.support_z);
            }).find("at least 10 points, got 9"),
            std::string::npos);
  std::vector<Vector3> ten(cloud.points.begin(), cloud.points.begin() + 10);
  EXPECT_EQ(error_of([&] { recognize_from_touch(library, kCandidates, ten, cloud.support_z); }), "(no error)");
  std::vector<Vector3> with_nan = cloud.points;
  with_nan[17].y() = std::nan("");
  EXPECT_NE(error_of([&] { recognize_from_touch(library, kCandidates, with_nan, cloud.support_z); }).find("point 17"),
            std::string::npos);
  EXPECT_NE(error_of([&] { recognize_from_touch(library, kCandidates, cloud.points, INFINITY); }).find("support_z"),
            std::string::npos);
  const std::string unknown = error_of([&] { recognize_from_touch(library, {"pepper_mill"}, cloud.points, 0); });
  EXPECT_NE(unknown.find("no model 'pepper_mill'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("salt_shaker"), std::string::npos) << unknown;  // says what there is
  EXPECT_NE(error_of([&] {
              recognize_from_touch(library, {"025_mug", "025_mug"}, cloud.points, 0);
            }).find("twice"),
            std::string::npos);
  TouchRecognitionSettings settings;
  settings.noise_m = -1;
  EXPECT_NE(error_of([&] { recognize_from_touch(library, kCandidates, cloud.points, 0, settings); }).find("noise_m"),
            std::string::npos);
  EXPECT_NE(error_of([&] { TouchRecognizer(shipped_library(), settings); }).find("noise_m"), std::string::npos);
  const TouchRecognizer recognizer(shipped_library());
  EXPECT_NE(error_of([&] { recognizer.recognize({"nothing"}, cloud.points, 0); }).find("no model 'nothing'"),
            std::string::npos);
}

TEST(TouchRecognition, TheShippedLibraryHasTheShakerAndNoRecordedViewForTouch) {
  const ModelLibrary& library = *shipped_library();
  const int shaker = library.find("salt_shaker");
  ASSERT_GE(shaker, 0);
  const Model& model = library.models[static_cast<size_t>(shaker)];
  EXPECT_TRUE(model.touch);
  EXPECT_GT(model.keypoints.size(), 100u);  // the camera can match it too
  EXPECT_NEAR(model.max_corner.z() - model.min_corner.z(), 0.08, 1e-4);
  EXPECT_NEAR((model.max_corner - model.min_corner).x(), 0.04, 1e-3);
  const int carton = library.find("milk_carton");
  ASSERT_GE(carton, 0);
  EXPECT_FALSE(library.models[static_cast<size_t>(carton)].touch);  // a recorded view: no back
  EXPECT_TRUE(library.models[static_cast<size_t>(library.find("005_tomato_soup_can"))].touch);
}

TEST(TouchRecognition, TheCameraRecogniserTellsTheShakerFromTheSoupCan) {
  // The shaker in the library must not take the can's label (nor the can the shaker's): a
  // synthetic tabletop with both in full view, from four sides.
  const auto can = ycb_mesh("005_tomato_soup_can", "tomato_soup_can_visual.obj");
  const mesh::TriangleMesh shaker = mesh::make_cylinder(0.02, 0.08, 32);
  Pipeline pipeline(testing::every_object_params(), shipped_library());
  int cans = 0, shakers = 0, wrong = 0;
  for (int view = 0; view < 4; ++view) {
    testing::SyntheticScene scene = testing::tabletop_scene(static_cast<uint32_t>(view + 1));
    scene.X_WorldCamera = testing::camera_looking_at(testing::kTableTarget, 0.9, 40.0, 90.0 * view);
    testing::SceneObject a, b;
    a.mesh = &shaker;
    a.X_WorldObject = make_pose_rpy(Vector3(0.6, 0.08, 0), 0, 0, 0);
    b.mesh = can.get();
    b.X_WorldObject = make_pose_rpy(Vector3(0.6, -0.08, 0), 0, 0, 0.3);
    scene.objects = {a, b};
    const FrameResult frame = pipeline.process(testing::render(scene).cloud, view, scene.X_WorldCamera);
    ASSERT_TRUE(frame.ok) << frame.failure;
    for (const ObjectResult& o : frame.objects) {
      std::printf("view %d: object at (%.2f, %.2f) labelled '%s' (%.2f)\n", view, o.centroid.x(), o.centroid.y(),
                  o.label.c_str(), o.confidence);
      const bool is_shaker = o.centroid.y() > 0;
      if (o.label == (is_shaker ? "salt_shaker" : "005_tomato_soup_can")) {
        ++(is_shaker ? shakers : cans);
      } else if (o.label != "unknown") {
        ++wrong;
      }
    }
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(cans, 4);
  EXPECT_GE(shakers, 3);
}

}  // namespace
}  // namespace proxfusion::perception
