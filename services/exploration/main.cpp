// exploration: finger behaviours (Algorithm 1's find_object_centroid) as goals.
#include "exploration.pb.h"
#include "proxfusion/exploration/exploration_service.h"

int main(int argc, char** argv) {
  proxfusion::pb::ExplorationConfig config;
  return proxfusion::run_service(argc, argv, "exploration", &config, [&](proxfusion::ServiceContext& context) {
    return std::make_shared<proxfusion::exploration::ExplorationService>(context, config);
  });
}
