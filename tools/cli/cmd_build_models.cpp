// proxfusion build-models [--spec FILE] [--out FILE] [--data-dir DIR]
// Builds perception's model library from its recipe (a ModelLibrarySpec text file; default the
// shipped deploy/config/perception_models.textproto) into one binary file (default the build
// tree's share/proxfusion/perception_models.pb, where the shipped perception config finds it).
// "${PROXFUSION_SHARED_DATA}" in the recipe's paths is --data-dir, else $PROXFUSION_SHARED_DATA,
// else the build's shared data folder (-DPROXFUSION_SHARED_DATA_DIR).
#include <chrono>
#include <cstdlib>
#include <iostream>

#include "cli.h"
#include "perception.pb.h"
#include "proxfusion/common/config.h"
#include "proxfusion/perception/model_library.h"

namespace proxfusion::cli {

namespace {

constexpr const char* kUsage =
    "usage: proxfusion build-models [--spec MODELS.textproto] [--out LIBRARY.pb] [--data-dir DIR]\n"
    "  builds perception's model library from its recipe (default: the shipped one, into the build tree)\n";

int run_build_models(Args args) {
  const std::string spec_path = take_option(args, "--spec", PROXFUSION_DEFAULT_MODEL_SPEC);
  const std::string out_path = take_option(args, "--out", PROXFUSION_DEFAULT_MODEL_LIBRARY);
  const char* env_data = std::getenv("PROXFUSION_SHARED_DATA");
  const std::string data_dir =
      take_option(args, "--data-dir", env_data && *env_data ? env_data : PROXFUSION_DEFAULT_SHARED_DATA_DIR);
  expect_positional(args, 0, "");
  pb::ModelLibrarySpec spec;
  ConfigFile::load(spec_path, &spec);  // throws naming file, line and field
  const auto start = std::chrono::steady_clock::now();
  const perception::ModelLibrary library = perception::build_library(spec, directory_of(spec_path), data_dir);
  perception::save_library(library, out_path);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const perception::Model& model : library.models) {
    std::cout << model.name << ": " << model.views << " views, " << model.keypoints.size() << " keypoints, "
              << model.dense.size() << " surface points, size " << (model.max_corner - model.min_corner).transpose()
              << " m";
    if (model.has_handle) std::cout << ", body radius " << model.body_radius << " m";
    std::cout << "  (" << model.source << ")\n";
  }
  std::cout << "wrote " << out_path << " (" << library.models.size() << " models, " << seconds << " s)\n";
  return 0;
}

}  // namespace

const Command kBuildModelsCommand = {"build-models", "build perception's model library from its recipe", kUsage,
                                     run_build_models};

}  // namespace proxfusion::cli
