// perception: table, objects (label, pose, centroid, track, handle) from the camera's points.
#include <memory>

#include "perception.pb.h"
#include "proxfusion/common/config.h"
#include "proxfusion/common/log.h"
#include "proxfusion/perception/adapter.h"
#include "proxfusion/perception/model_library.h"
#include "proxfusion/transport/leadership.h"
#include "proxfusion/transport/service_main.h"

int main(int argc, char** argv) {
  proxfusion::pb::PerceptionConfig config;
  return proxfusion::run_service(argc, argv, "perception", &config, [&](proxfusion::ServiceContext& context) {
    // Rules between fields (each field's own range is in the schema).
    const auto& s = config.segmentation();
    if (s.max_height_m() <= s.min_height_m())
      context.config_file.fail("segmentation.max_height_m", "must exceed min_height_m");
    if (s.max_cluster_points() < s.min_cluster_points()) {
      context.config_file.fail("segmentation.max_cluster_points", "must be at least min_cluster_points");
    }
    if (config.recognition().accept_confidence() < config.recognition().min_confidence()) {
      context.config_file.fail("recognition.accept_confidence", "must be at least min_confidence");
    }
    std::shared_ptr<const proxfusion::perception::ModelLibrary> library;
    if (config.recognition().enabled()) {
      // A missing or unreadable library is a configuration error (exit 2, naming the field).
      const std::string path =
          proxfusion::resolve_path(proxfusion::directory_of(context.config_path), config.model_library());
      try {
        library = std::make_shared<proxfusion::perception::ModelLibrary>(proxfusion::perception::load_library(path));
      } catch (const proxfusion::perception::LibraryError& error) {
        context.config_file.fail("model_library", error.what());
      }
      PF_LOG(Info) << "model library " << path << ": " << library->models.size() << " models";
    }
    proxfusion::perception::ShareProvider share;
    if (const proxfusion::Leadership* replicas = context.replicas) {
      // SHARED_STREAM: this replica's place among the alive replicas, as the group sees it now.
      share = [replicas] {
        return proxfusion::perception::ReplicaShare{replicas->election().slot(), replicas->election().members().size()};
      };
    }
    return std::make_shared<proxfusion::perception::PerceptionAdapter>(context.node, config, library, share);
  });
}
