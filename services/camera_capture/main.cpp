// camera_capture: one RGB-D camera (sim, replay or openni2) -> colour, depth, camera_info and an
// organized XYZRGB cloud on rt/<camera_id>/... . See README.md.
#include <memory>

#include "camera_capture.pb.h"
#include "proxfusion/camera_capture/camera_capture_adapter.h"
#include "proxfusion/camera_capture/openni2_source.h"
#include "proxfusion/camera_capture/replay_source.h"
#include "proxfusion/common/config.h"
#include "proxfusion/transport/service_main.h"

namespace {

using namespace proxfusion::camera_capture;

proxfusion::camera_capture::Intrinsics to_intrinsics(const proxfusion::pb::CameraIntrinsics& m) {
  Intrinsics k;
  k.width = m.width();
  k.height = m.height();
  k.fx = m.fx();
  k.fy = m.fy();
  k.cx = m.cx();
  k.cy = m.cy();
  k.depth_scale = m.depth_scale();
  k.distortion_model = m.distortion_model();
  k.d.assign(m.d().begin(), m.d().end());
  return k;
}

std::unique_ptr<FrameSource> make_source(proxfusion::ServiceContext& context,
                                         const proxfusion::pb::CameraCaptureConfig& config) {
  const std::string& source = config.source();
  if (source == "sim") {
    return std::make_unique<SimSource>(context.node, config.sim().topic(), config.sim().queue_depth());
  }
  if (source == "replay") {
    if (config.replay().path().empty()) context.config_file.fail("replay.path", "is required for source \"replay\"");
    ReplaySettings settings;
    settings.path = proxfusion::resolve_path(proxfusion::directory_of(context.config_path), config.replay().path());
    settings.rate_hz = config.replay().rate_hz();
    settings.loop = config.replay().loop();
    return std::make_unique<ReplaySource>(settings);  // throws on an unreadable recording: exit 4
  }
  if (source == "openni2") {
    const auto& o = config.openni2();
    OpenNI2Settings settings;
    settings.device_uri = o.device_uri();
    settings.width = o.width();
    settings.height = o.height();
    settings.fps = o.fps();
    settings.register_depth_to_color = o.register_depth_to_color();
    settings.max_pair_skew_s = o.max_pair_skew_s();
    if (o.has_intrinsics()) settings.intrinsics = to_intrinsics(o.intrinsics());
    return make_openni2_source(settings);  // throws when no device is connected: exit 4
  }
  context.config_file.fail("source", "must be \"sim\", \"replay\" or \"openni2\" (is \"" + source + "\")");
}

}  // namespace

int main(int argc, char** argv) {
  proxfusion::pb::CameraCaptureConfig config;
  return proxfusion::run_service(argc, argv, "camera_capture", &config, [&](proxfusion::ServiceContext& context) {
    const std::string id_problem = validate_camera_id(config.camera_id());
    if (!id_problem.empty()) context.config_file.fail("camera_id", id_problem);
    CaptureSettings settings;
    settings.camera_id = config.camera_id();
    settings.frame_id = config.frame_id();
    settings.publish_points = config.publish_points();
    settings.publish_plain_frames = config.publish_plain_frames();
    settings.raw_extrinsics_topic = config.raw_extrinsics_topic();
    settings.corrected_extrinsics_topic = config.corrected_extrinsics_topic();
    return std::make_shared<CameraCaptureAdapter>(context.node, settings, make_source(context, config));
  });
}
