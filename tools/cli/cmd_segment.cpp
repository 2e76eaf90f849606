// proxfusion segment CLOUD.pcd [--json] [--config perception.textproto] [--models LIBRARY.pb]
//                               [--no-recognition]
// Runs perception's pipeline on one PCD cloud, in the cloud's own frame: the table plane
// (coefficients, inlier count) and every object (centroid, points, axis-aligned extent, label and
// confidence when recognised, handle result for models with a handle).
#include <fstream>
#include <iostream>

#include "cli.h"
#include "json_print.h"
#include "perception.pb.h"
#include "proxfusion/common/config.h"
#include "proxfusion/perception/pcd_io.h"
#include "proxfusion/perception/pipeline.h"
#include "proxfusion/perception/report.h"
#include "proxfusion/perception/settings.h"

namespace proxfusion::cli {

namespace {

constexpr const char* kUsage =
    "usage: proxfusion segment CLOUD.pcd [--json] [--config perception.textproto] [--models LIBRARY.pb]\n"
    "                          [--no-recognition]\n"
    "  table plane and objects of one PCD cloud, in the cloud's own frame; exit 3 when no table is found\n";

int run_segment(Args args) {
  const bool json = take_flag(args, "--json");
  const bool no_recognition = take_flag(args, "--no-recognition");
  const std::string config_path = take_option(args, "--config", "");
  std::string models_path = take_option(args, "--models", "");
  expect_positional(args, 1, "CLOUD.pcd");
  const perception::Cloud cloud = perception::load_pcd(args[0]);
  pb::PerceptionConfig config;  // schema defaults unless a file is given
  if (!config_path.empty()) ConfigFile::load(config_path, &config);
  perception::PipelineParams params = perception::pipeline_params(config);
  std::shared_ptr<const perception::ModelLibrary> library;
  if (params.recognition_enabled && !no_recognition) {
    const bool explicit_models = !models_path.empty();
    if (!explicit_models) {
      models_path = config_path.empty() ? PROXFUSION_DEFAULT_MODEL_LIBRARY
                                        : resolve_path(directory_of(config_path), config.model_library());
    }
    if (explicit_models || std::ifstream(models_path).good()) {
      library = std::make_shared<perception::ModelLibrary>(perception::load_library(models_path));
    } else {
      std::cerr << "proxfusion segment: no model library at " << models_path
                << " (run `proxfusion build-models`); objects stay unlabelled\n";
    }
  }
  params.recognition_enabled = static_cast<bool>(library);
  params.max_recognitions_per_frame = 0;   // one frame: recognise every object
  params.recognize_in_background = false;  // ...inside it: there is no next frame to give results to
  perception::Pipeline pipeline(params, library);
  const perception::FrameResult frame = pipeline.process(cloud, 0, Isometry3::Identity());

  pb::SegmentReport report;
  report.set_cloud(args[0]);
  report.set_width(cloud.width);
  report.set_height(cloud.height);
  perception::fill_segment_report(frame, &report);
  if (json) {
    std::cout << to_json(report);
  } else {
    std::cout << args[0] << ": " << cloud.width << " x " << cloud.height << ", " << report.finite_points()
              << " finite points, " << frame.timings.total_ms << " ms\n";
    if (!frame.segmentation.plane_found) {
      std::cout << "no table: " << frame.failure << "\n";
    } else {
      const auto& p = report.plane();
      std::cout << "plane " << p.coefficients(0) << " x + " << p.coefficients(1) << " y + " << p.coefficients(2)
                << " z + " << p.coefficients(3) << " = 0, " << p.inlier_count() << " inliers\n";
      for (const pb::ObjectReport& o : report.object()) {
        std::cout << "  object " << o.index() << ": " << o.point_count() << " points at (" << o.centroid().x() << ", "
                  << o.centroid().y() << ", " << o.centroid().z() << "), extent (" << o.extent().x() << ", "
                  << o.extent().y() << ", " << o.extent().z() << "), " << o.label();
        if (o.has_confidence()) std::cout << " (" << o.confidence() << ")";
        if (o.has_handle()) std::cout << (o.handle().visible() ? ", handle visible" : ", handle not visible");
        std::cout << "\n";
      }
    }
  }
  return frame.segmentation.plane_found ? 0 : 3;
}

}  // namespace

const Command kSegmentCommand = {"segment", "table plane and objects of a PCD cloud (perception's pipeline)", kUsage,
                                 run_segment};

}  // namespace proxfusion::cli
