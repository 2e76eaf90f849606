// perception: table, objects (label, pose, centroid, track, handle) from the camera's points.
#include <memory>

#include "perception.pb.h"
#include "proxfusion/common/config.h"
#include "proxfusion/common/log.h"
#include "proxfusion/perception/adapter.h"
#include "proxfusion/perception/model_library.h"
#include "proxfusion/transport/service_main.h"

int main(int argc, char** argv) {
  proxfusion::pb::PerceptionConfig config;
  return proxfusion::run_service(argc, argv, "perception", &config, [&](proxfusion::ServiceContext& context) {
    std::shared_ptr<const proxfusion::perception::ModelLibrary> library;
    if (config.recognition().enabled()) {
      // A missing or unreadable library is a configuration error (exit 2, naming the field).
      const std::string path = proxfusion::resolve_path(proxfusion::directory_of(context.config_path), config.model_library());
      try {
        library = std::make_shared<proxfusion::perception::ModelLibrary>(proxfusion::perception::load_library(path));
      } catch (const proxfusion::perception::LibraryError& error) {
        context.config_file.fail("model_library", error.what());
      }
      PF_LOG(Info) << "model library " << path << ": " << library->models.size() << " models";
    }
    return std::make_shared<proxfusion::perception::PerceptionAdapter>(context.node, config, library);
  });
}
