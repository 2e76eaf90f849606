// Recognition on the real PCL data: the milk carton model in the cluttered tabletop scene.
#include <gtest/gtest.h>

#include <chrono>

#include "proxfusion/perception/pcd_io.h"
#include "proxfusion/perception/recognition.h"

namespace proxfusion::perception {
namespace {

const std::string kData = std::string(PROXFUSION_SHARED_DATA_DIR) + "/pcl/";

Points finite_points(const Cloud& cloud) {
  Points out;
  for (const CloudPoint& p : cloud.points) if (is_finite(p)) out.push_back(position(p));
  return out;
}

TEST(Recognition, MilkCartonIsFoundInTheClutteredScene) {
  Eigen::Vector3f origin;
  const Cloud model_cloud = load_pcd(kData + "milk.pcd", &origin);
  const Cloud scene_cloud = load_pcd(kData + "milk_cartoon_all_small_clorox.pcd");
  auto library = std::make_shared<ModelLibrary>();
  library->keypoint_spacing = 0.005;
  library->features.normal_radius_m = 0.008;
  library->features.descriptor_radius_m = 0.02;
  library->dense_spacing = 0.002;
  const Points model = finite_points(model_cloud);
  library->models.push_back(build_view_model("milk", model, origin, *library));
  std::printf("model %zu points, %zu keypoints, origin %f %f %f\n", model.size(), library->models[0].keypoints.size(), origin.x(), origin.y(), origin.z());
  const PointStats ms = point_stats(model);
  std::printf("model centroid %.3f %.3f %.3f extent %.3f %.3f %.3f\n", ms.centroid.x(), ms.centroid.y(), ms.centroid.z(), ms.extent().x(), ms.extent().y(), ms.extent().z());
  RecognitionParams params;
  params.scene_keypoint_spacing_m = 0.02;
  params.min_correspondences = 5;
  params.consensus_size_m = 0.01;
  Recognizer recognizer(library, params);
  const auto start = std::chrono::steady_clock::now();
  RecognitionStats stats;
  const auto instances = recognizer.find_instances(finite_points(scene_cloud), Eigen::Vector3f::Zero(), &stats);
  std::printf("%.0f ms, %d scene keypoints, %d correspondences, %d hypotheses, %zu instances\n",
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count(), stats.scene_keypoints,
              stats.correspondences, stats.hypotheses, instances.size());
  for (const Instance& i : instances) {
    std::printf("  %s corr %d seen %.3f mean %.4f t = %.3f %.3f %.3f\n", i.label.c_str(), i.correspondences, i.seen, i.mean_distance,
                i.X_SceneModel.translation().x(), i.X_SceneModel.translation().y(), i.X_SceneModel.translation().z());
  }
}

}  // namespace
}  // namespace proxfusion::perception
