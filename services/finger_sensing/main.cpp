// finger_sensing: counts of the 16 finger sensors -> distances, contacts, sensor poses and
// proximity points (services/finger_sensing/README.md).
#include "finger_sensing.pb.h"
#include "proxfusion/finger_sensing/finger_sensing_adapter.h"
#include "proxfusion/transport/service_main.h"

int main(int argc, char** argv) {
  proxfusion::pb::FingerSensingConfig config;
  return proxfusion::run_service(argc, argv, "finger_sensing", &config, [&](proxfusion::ServiceContext& context) {
    return proxfusion::finger_sensing::make_finger_sensing(context, config);
  });
}
