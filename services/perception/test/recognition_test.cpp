// Recognition on real data (PCL's milk carton in its cluttered tabletop capture) and the model
// library: building, saving, loading, and refusing bad files.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <unordered_map>

#include "perception.pb.h"
#include "proxfusion/perception/model_library.h"
#include "proxfusion/perception/pcd_io.h"
#include "proxfusion/perception/pipeline.h"
#include "proxfusion/perception/recognition.h"
#include "support/synthetic_scene.h"

namespace proxfusion::perception {
namespace {

const std::string kData = std::string(PROXFUSION_SHARED_DATA_DIR) + "/pcl/";

Points finite_points(const Cloud& cloud) {
  Points out;
  for (const CloudPoint& p : cloud.points) {
    if (is_finite(p)) out.push_back(position(p));
  }
  return out;
}

std::shared_ptr<const ModelLibrary> shipped_library() {
  static const auto lib = std::make_shared<const ModelLibrary>(load_library(PERCEPTION_MODELS_FILE));
  return lib;
}

// A one-model library from milk.pcd with the shipped recipe's feature parameters.
std::shared_ptr<ModelLibrary> milk_library() {
  const pb::ModelLibrarySpec defaults;
  auto library = std::make_shared<ModelLibrary>();
  library->keypoint_spacing = defaults.model_keypoint_spacing_m();
  library->features.normal_radius_m = defaults.normal_radius_m();
  library->features.descriptor_radius_m = defaults.descriptor_radius_m();
  library->dense_spacing = defaults.dense_spacing_m();
  Eigen::Vector3f origin;
  const Cloud model = load_pcd(kData + "milk.pcd", &origin);
  library->models.push_back(build_view_model("milk", finite_points(model), origin, *library));
  return library;
}

// Distance from each query to its nearest point of `cloud`, up to `limit` (larger: limit).
class NearestWithin {
 public:
  NearestWithin(const Points& cloud, double limit) : cell_(limit), limit_(limit) {
    for (size_t i = 0; i < cloud.size(); ++i) grid_[key(cloud[i], 0, 0, 0)].push_back(cloud[i]);
  }
  double operator()(const Eigen::Vector3f& q) const {
    double best = limit_;
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = grid_.find(key(q, dx, dy, dz));
          if (it == grid_.end()) continue;
          for (const Eigen::Vector3f& p : it->second) best = std::min(best, static_cast<double>((p - q).norm()));
        }
      }
    }
    return best;
  }

 private:
  int64_t key(const Eigen::Vector3f& p, int dx, int dy, int dz) const {
    const auto c = [&](float v, int d) { return static_cast<int64_t>(std::floor(v / cell_)) + d + (1 << 20); };
    return (c(p.x(), dx) << 42) | (c(p.y(), dy) << 21) | c(p.z(), dz);
  }
  double cell_, limit_;
  std::unordered_map<int64_t, Points> grid_;
};

TEST(Recognition, TheMilkCartonIsFoundInTheClutteredSceneAndItsPosePutsTheModelOnTheScene) {
  const Points model = finite_points(load_pcd(kData + "milk.pcd"));
  const Points scene = finite_points(load_pcd(kData + "milk_cartoon_all_small_clorox.pcd"));
  RecognitionParams params;
  params.scene_keypoint_spacing_m = 0.02;  // the whole scene, as `proxfusion recognize` does by default
  Recognizer recognizer(milk_library(), params);
  RecognitionStats stats;
  const auto start = std::chrono::steady_clock::now();
  const std::vector<Instance> instances = recognizer.find_instances(scene, Eigen::Vector3f::Zero(), &stats);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  for (const Instance& i : instances) {
    std::printf("instance: %d correspondences, seen %.2f, mean %.4f, t %.3f %.3f %.3f\n", i.correspondences, i.seen,
                i.mean_distance, i.X_SceneModel.translation().x(), i.X_SceneModel.translation().y(),
                i.X_SceneModel.translation().z());
  }
  ASSERT_EQ(instances.size(), 1u) << "the carton once, nothing else";
  const Instance& milk = instances.front();

  // The measure: distance from each model point, moved by the recognised pose, to its nearest
  // scene point. Threshold: mean below 2 mm and 95 % within 5 mm (the capture's depth resolution
  // at 0.8 m is ~2 mm; a pose off by 1 cm or 2 degrees fails both).
  const NearestWithin nearest(scene, 0.02);
  const Eigen::Isometry3f X = milk.X_SceneModel.cast<float>();
  double sum = 0;
  size_t within = 0;
  for (const Eigen::Vector3f& p : model) {
    const double d = nearest(X * p);
    sum += d;
    within += d <= 0.005 ? 1 : 0;
  }
  const double mean = sum / static_cast<double>(model.size());
  const double fraction = static_cast<double>(within) / static_cast<double>(model.size());
  std::printf(
      "milk: %d scene keypoints, %d correspondences, %d supporting, pose t = (%.4f %.4f %.4f) m, rotation %.3f deg; "
      "model points to scene: mean %.2f mm, %.1f%% within 5 mm; %.0f ms\n",
      stats.scene_keypoints, stats.correspondences, milk.correspondences, milk.X_SceneModel.translation().x(),
      milk.X_SceneModel.translation().y(), milk.X_SceneModel.translation().z(),
      Eigen::AngleAxisd(milk.X_SceneModel.linear()).angle() * 180 / M_PI, mean * 1e3, fraction * 100, ms);
  EXPECT_LT(mean, 0.002);
  EXPECT_GT(fraction, 0.95);
  // milk.pcd was cut out of this capture, so the true pose is the identity.
  EXPECT_LT(milk.X_SceneModel.translation().norm(), 0.005);
  EXPECT_LT(Eigen::AngleAxisd(milk.X_SceneModel.linear()).angle(), 2 * M_PI / 180);
  EXPECT_GE(milk.correspondences, 5);
}

TEST(Recognition, TheMilkCartonIsNotFoundWhereThereIsNone) {
  testing::SyntheticScene scene = testing::tabletop_scene(4);
  testing::add_cubes(&scene, 5, 4);
  RecognitionParams params;
  params.scene_keypoint_spacing_m = 0.02;
  Recognizer recognizer(milk_library(), params);
  EXPECT_TRUE(recognizer.find_instances(finite_points(testing::render(scene).cloud), Eigen::Vector3f::Zero()).empty());
}

TEST(Recognition, ThePipelineLabelsTheCartonOfTheRealSceneWithTheShippedLibrary) {
  const Cloud cloud = load_pcd(kData + "milk_cartoon_all_small_clorox.pcd");
  Pipeline pipeline(testing::every_object_params(), shipped_library());
  const FrameResult frame = pipeline.process(cloud, 0, Isometry3::Identity());
  ASSERT_TRUE(frame.ok) << frame.failure;
  const ObjectResult* carton = nullptr;
  for (const ObjectResult& o : frame.objects) {
    if ((o.centroid_camera - Vector3(-0.056, -0.137, 0.774)).norm() < 0.03) carton = &o;
  }
  ASSERT_NE(carton, nullptr);
  EXPECT_EQ(carton->label, "milk_carton");
  EXPECT_GT(carton->confidence, 0.5);
  int other_cartons = 0;
  for (const ObjectResult& o : frame.objects) other_cartons += (&o != carton && o.label == "milk_carton") ? 1 : 0;
  EXPECT_EQ(other_cartons, 0);
  std::printf("real scene: %zu objects, carton labelled %s (%.2f), %.0f ms\n", frame.objects.size(),
              carton->label.c_str(), carton->confidence, frame.timings.total_ms);
}

TEST(ModelLibrary, TheShippedLibraryHasEveryModelAndTheMugsBody) {
  const ModelLibrary& library = *shipped_library();
  for (const char* name : {"wooden_cube", "025_mug", "024_bowl", "005_tomato_soup_can", "milk_carton"}) {
    const int index = library.find(name);
    ASSERT_GE(index, 0) << name;
    const Model& model = library.models[static_cast<size_t>(index)];
    EXPECT_GT(model.keypoints.size(), 100u) << name;
    EXPECT_EQ(model.descriptors.size(), model.keypoints.size() * kDescriptorSize) << name;
  }
  const Model& mug = library.models[static_cast<size_t>(library.find("025_mug"))];
  ASSERT_TRUE(mug.has_handle);
  // The YCB mesh: body 81 mm across (its rim lip 93 mm), axis 3 mm behind the origin along -x.
  EXPECT_NEAR(mug.body_radius, 0.0408, 0.0015);
  EXPECT_NEAR(mug.body_axis_point.x(), -0.003, 0.002);
  EXPECT_NEAR(mug.body_axis_point.y(), 0.0, 0.002);
  const Model& cube = library.models[static_cast<size_t>(library.find("wooden_cube"))];
  EXPECT_NEAR((cube.max_corner - cube.min_corner).maxCoeff(), 0.025, 1e-6);
}

TEST(ModelLibrary, ALibrarySavedIsTheLibraryLoaded) {
  ModelLibrary library;
  ViewOptions views;
  views.azimuths = 4;
  views.elevations_deg = {40};
  library.models.push_back(build_mesh_model("box", mesh::make_box(Vector3(0.05, 0.03, 0.02)), views, library, false));
  const std::string path = ::testing::TempDir() + "/perception_library_test.pb";
  save_library(library, path);
  const ModelLibrary loaded = load_library(path);
  ASSERT_EQ(loaded.models.size(), 1u);
  EXPECT_EQ(loaded.models[0].name, "box");
  EXPECT_EQ(loaded.models[0].views, 4);
  EXPECT_EQ(loaded.models[0].keypoints.size(), library.models[0].keypoints.size());
  EXPECT_EQ(loaded.models[0].descriptors, library.models[0].descriptors);
  EXPECT_EQ(loaded.models[0].dense.size(), library.models[0].dense.size());
  EXPECT_DOUBLE_EQ(loaded.features.descriptor_radius_m, library.features.descriptor_radius_m);
}

TEST(ModelLibrary, AMissingOrDamagedLibraryIsAClearError) {
  const auto message = [](const std::string& path) {
    try {
      load_library(path);
    } catch (const LibraryError& error) {
      return std::string(error.what());
    }
    return std::string("(loaded)");
  };
  EXPECT_NE(message("/nonexistent/models.pb").find("build-models"), std::string::npos);
  const std::string garbage = ::testing::TempDir() + "/perception_garbage.pb";
  std::ofstream(garbage) << "this is not a library";
  EXPECT_NE(message(garbage).find("not a model library"), std::string::npos) << message(garbage);
  pb::ModelLibrary file;
  file.set_format_version(1);
  file.set_normal_radius_m(0.008);
  file.set_descriptor_radius_m(0.02);
  file.set_dense_spacing_m(0.002);
  pb::LibraryModel* model = file.add_model();
  model->set_name("broken");
  for (int i = 0; i < 6; ++i) model->add_keypoint_xyz(0.f);
  for (int i = 0; i < 352; ++i) model->add_shot(0.f);  // two keypoints, one descriptor
  for (int i = 0; i < 3; ++i) model->add_dense_xyz(0.f);
  const std::string inconsistent = ::testing::TempDir() + "/perception_inconsistent.pb";
  {
    std::ofstream out(inconsistent, std::ios::binary);
    file.SerializeToOstream(&out);
  }
  EXPECT_NE(message(inconsistent).find("descriptors do not match keypoints"), std::string::npos)
      << message(inconsistent);
  file.set_format_version(7);
  {
    std::ofstream out(inconsistent, std::ios::binary);
    file.SerializeToOstream(&out);
  }
  EXPECT_NE(message(inconsistent).find("format 7"), std::string::npos) << message(inconsistent);
}

}  // namespace
}  // namespace proxfusion::perception
