// robot_sim: the simulated robot, camera, fingers and scene.
#include "proxfusion/robot_sim/sim_service.h"
#include "robot_sim.pb.h"

int main(int argc, char** argv) {
  proxfusion::pb::RobotSimConfig config;
  return proxfusion::run_service(argc, argv, "robot_sim", &config, [&](proxfusion::ServiceContext& context) {
    return std::make_shared<proxfusion::sim::SimService>(context, config);
  });
}
