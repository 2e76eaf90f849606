#pragma once
// The service's Protobuf configuration (perception.proto) as core parameters, so the service and
// the `proxfusion segment` command run the same pipeline from the same file.
#include "proxfusion/perception/pipeline.h"

namespace proxfusion::pb {
class PerceptionConfig;
}

namespace proxfusion::perception {

PipelineParams pipeline_params(const pb::PerceptionConfig& config);

}  // namespace proxfusion::perception
