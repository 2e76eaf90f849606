// coordinator: sequences the experiments (Table I) and writes the reports.
#include "coordinator.pb.h"
#include "proxfusion/coordinator/coordinator_service.h"

int main(int argc, char** argv) {
  proxfusion::pb::CoordinatorConfig config;
  return proxfusion::run_service(argc, argv, "coordinator", &config, [&](proxfusion::ServiceContext& context) {
    return std::make_shared<proxfusion::coordinator::CoordinatorService>(context, config);
  });
}
