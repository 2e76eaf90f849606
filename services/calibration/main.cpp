// calibration: the touch-corrected camera-to-robot transform.
#include "calibration.pb.h"
#include "proxfusion/calibration/calibration_service.h"

int main(int argc, char** argv) {
  proxfusion::pb::CalibrationConfig config;
  return proxfusion::run_service(argc, argv, "calibration", &config, [&](proxfusion::ServiceContext& context) {
    return std::make_shared<proxfusion::calibration::CalibrationService>(context, config);
  });
}
