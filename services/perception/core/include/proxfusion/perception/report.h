#pragma once
// Results as the Protobuf report messages of perception.proto (printed as JSON by the CLI).
#include <string>
#include <vector>

#include "proxfusion/perception/pipeline.h"

namespace proxfusion::pb {
class SegmentReport;
class InstanceReport;
}  // namespace proxfusion::pb

namespace proxfusion::perception {

/// Plane, objects and counts of one frame processed in the cloud's own frame.
void fill_segment_report(const FrameResult& frame, pb::SegmentReport* report);
void fill_instance_report(const Instance& instance, pb::InstanceReport* report);

}  // namespace proxfusion::perception
