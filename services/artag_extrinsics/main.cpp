// artag_extrinsics: X_BaseCamera from the AprilTag on the wrist. See README.md.
#include <memory>

#include "artag_extrinsics.pb.h"
#include "proxfusion/artag_extrinsics/artag_extrinsics_adapter.h"
#include "proxfusion/transport/service_main.h"

int main(int argc, char** argv) {
  proxfusion::pb::ArtagExtrinsicsConfig config;
  return proxfusion::run_service(argc, argv, "artag_extrinsics", &config, [&](proxfusion::ServiceContext& context) {
    using namespace proxfusion::artag_extrinsics;
    bool known = false;
    for (const std::string& family : tag_families()) known = known || family == config.detector().family();
    if (!known) context.config_file.fail("detector.family", "unknown tag family '" + config.detector().family() + "'");
    if (config.window().min_frames() > config.window().size()) {
      context.config_file.fail("window.min_frames", "must not exceed window.size");
    }
    return std::make_shared<ArtagExtrinsicsAdapter>(context.node, estimator_settings(config), adapter_topics(config));
  });
}
