// proxfusion recognize --model MODEL.pcd --scene SCENE.pcd [--json] [--config perception.textproto]
//                      [--scene-spacing M] [--min-confidence F]
// Finds the instances of one PCD model in a whole PCD scene, in the scene's own frame: each with
// its pose (translation, quaternion) and the correspondences supporting it. The model is
// described like a library model (the recipe's feature defaults), the scene at --scene-spacing.
#include <chrono>
#include <iostream>

#include "cli.h"
#include "json_print.h"
#include "perception.pb.h"
#include "proxfusion/common/config.h"
#include "proxfusion/perception/pcd_io.h"
#include "proxfusion/perception/recognition.h"
#include "proxfusion/perception/report.h"
#include "proxfusion/perception/settings.h"

namespace proxfusion::cli {

namespace {
perception::Points finite_points(const perception::Cloud& cloud) {
  perception::Points points;
  points.reserve(cloud.size());
  for (const perception::CloudPoint& p : cloud.points) {
    if (perception::is_finite(p)) points.push_back(perception::position(p));
  }
  return points;
}

std::string stem(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  const size_t dot = name.find_last_of('.');
  return dot == std::string::npos ? name : name.substr(0, dot);
}

constexpr const char* kUsage =
    "usage: proxfusion recognize --model MODEL.pcd --scene SCENE.pcd [--json] [--config perception.textproto]\n"
    "                            [--scene-spacing M] [--min-confidence F]\n"
    "  instances of one PCD model in a PCD scene, with their poses; exit 3 when there is none\n";

int run_recognize(Args args) {
  const bool json = take_flag(args, "--json");
  const std::string model_path = take_option(args, "--model", "");
  const std::string scene_path = take_option(args, "--scene", "");
  const std::string config_path = take_option(args, "--config", "");
  // Below 2 mm the scene's keypoints outnumber its points on a Kinect-like cloud; above 0.5 m
  // there are none.
  const double spacing = to_number("--scene-spacing", take_option(args, "--scene-spacing", "0.02"), 0.002, 0.5);
  const std::string min_confidence = take_option(args, "--min-confidence", "");
  expect_positional(args, 0, "");
  if (model_path.empty()) throw UsageError("--model MODEL.pcd is required");
  if (scene_path.empty()) throw UsageError("--scene SCENE.pcd is required");
  const double confidence = min_confidence.empty() ? -1.0 : to_number("--min-confidence", min_confidence, 0.0, 1.0);
  pb::PerceptionConfig config;
  if (!config_path.empty()) ConfigFile::load(config_path, &config);
  perception::RecognitionParams params = perception::pipeline_params(config).recognition;
  params.scene_keypoint_spacing_m = spacing;
  if (confidence >= 0.0) params.min_scene_confidence = confidence;

  const auto start = std::chrono::steady_clock::now();
  const pb::ModelLibrarySpec defaults;  // the recipe's feature parameters
  auto library = std::make_shared<perception::ModelLibrary>();
  library->keypoint_spacing = defaults.model_keypoint_spacing_m();
  library->features.normal_radius_m = defaults.normal_radius_m();
  library->features.descriptor_radius_m = defaults.descriptor_radius_m();
  library->dense_spacing = defaults.dense_spacing_m();
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  const perception::Points model_points = finite_points(perception::load_pcd(model_path, &origin));
  if (model_points.empty()) throw std::runtime_error(model_path + ": no finite points to build a model from");
  Eigen::Vector3f scene_origin = Eigen::Vector3f::Zero();
  const perception::Points scene_points = finite_points(perception::load_pcd(scene_path, &scene_origin));
  if (scene_points.empty()) throw std::runtime_error(scene_path + ": no finite points to search");
  library->models.push_back(perception::build_view_model(stem(model_path), model_points, origin, *library));
  perception::Recognizer recognizer(library, params);
  perception::RecognitionStats stats;
  const std::vector<perception::Instance> instances = recognizer.find_instances(scene_points, scene_origin, &stats);

  pb::RecognizeReport report;
  report.set_model(model_path);
  report.set_scene(scene_path);
  report.set_model_keypoints(static_cast<uint32_t>(library->models[0].keypoints.size()));
  report.set_scene_keypoints(static_cast<uint32_t>(stats.scene_keypoints));
  report.set_correspondences(static_cast<uint32_t>(stats.correspondences));
  for (const perception::Instance& instance : instances)
    perception::fill_instance_report(instance, report.add_instance());
  report.set_milliseconds(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  if (json) {
    std::cout << to_json(report);
  } else {
    std::cout << report.model_keypoints() << " model keypoints, " << report.scene_keypoints() << " scene keypoints, "
              << report.correspondences() << " correspondences, " << instances.size() << " instance(s), "
              << report.milliseconds() << " ms\n";
    for (const pb::InstanceReport& i : report.instance()) {
      std::cout << "  " << i.label() << ": t = (" << i.translation().x() << ", " << i.translation().y() << ", "
                << i.translation().z() << ") q = (" << i.rotation().w() << ", " << i.rotation().x() << ", "
                << i.rotation().y() << ", " << i.rotation().z() << "), " << i.correspondences()
                << " correspondences, seen " << i.seen_fraction() << ", mean distance " << i.mean_distance_m()
                << " m\n";
    }
  }
  return instances.empty() ? 3 : 0;
}

}  // namespace

const Command kRecognizeCommand = {"recognize", "instances of a PCD model in a PCD scene, with their poses", kUsage,
                                   run_recognize};

}  // namespace proxfusion::cli
