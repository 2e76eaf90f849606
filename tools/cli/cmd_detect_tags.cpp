// proxfusion detect-tags IMAGE [--camera-info FILE | --fx F --fy F --cx C --cy C] [--tag-size M]
//                              [--family F] [--quad-decimate D] [--no-refine-edges] [--threads N] [--json]
// Runs the detector of artag_extrinsics on one image file and prints every detection: id, the
// four corners in pixels (libapriltag's order and pixel convention), the decision margin and,
// with intrinsics and a tag size, the tag pose in the camera's optical frame.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <stdexcept>

#include "artag_extrinsics.pb.h"
#include "cli.h"
#include "json_print.h"
#include "proxfusion/artag_extrinsics/tag_pose.h"
#include "proxfusion/camera_capture/replay.h"
#include "proxfusion/common/proto_geometry.h"

namespace proxfusion::cli {

namespace {

constexpr const char* kUsage =
    "usage: proxfusion detect-tags IMAGE [--camera-info FILE | --fx F --fy F --cx C --cy C] [--tag-size M]\n"
    "                              [--settings photo|frame] [--family F] [--quad-decimate D]\n"
    "                              [--refine-edges | --no-refine-edges] [--threads N] [--json]\n"
    "  AprilTag detections of one image file (ids, corners in pixels, decision margin); their poses in the\n"
    "  camera's optical frame with intrinsics and a tag size (m).\n"
    "  --settings photo (default): quad_decimate 1, refine_edges off, the settings of the library's own\n"
    "  regression test: every tag it finds in a still photo. --settings frame: the artag_extrinsics\n"
    "  service's frame-rate defaults (quad_decimate 1.5, refine_edges on; 4 ms instead of 20 ms per\n"
    "  640x480 frame, but small tags of a photo are missed). --quad-decimate and --[no-]refine-edges\n"
    "  override either.\n";

// The settings a still photo is detected with: the library test's (libapriltag test/test_detection.c)
// find 47 of the 47 tags of the reference photos of /work/shared/data/apriltag; the service's
// frame-rate defaults (quad_decimate 1.5) find 41.
artag_extrinsics::DetectorSettings photo_settings() {
  artag_extrinsics::DetectorSettings settings;
  settings.quad_decimate = 1.0;
  settings.refine_edges = false;
  return settings;
}

constexpr double kMaxPixels = 1e6;  // focal lengths and principal points, px

int run_detect_tags(Args args) {
  const bool json = take_flag(args, "--json");
  const bool no_refine = take_flag(args, "--no-refine-edges");
  const bool refine = take_flag(args, "--refine-edges");
  if (refine && no_refine) throw UsageError("give --refine-edges or --no-refine-edges, not both");
  const std::string preset = take_option(args, "--settings", "photo");
  if (preset != "photo" && preset != "frame") throw UsageError("--settings is photo or frame (got '" + preset + "')");
  const std::string info_file = take_option(args, "--camera-info", "");
  const std::string fx = take_option(args, "--fx", ""), fy = take_option(args, "--fy", "");
  const std::string cx = take_option(args, "--cx", ""), cy = take_option(args, "--cy", "");
  const std::string tag_size_text = take_option(args, "--tag-size", "");
  artag_extrinsics::DetectorSettings settings =
      preset == "photo" ? photo_settings() : artag_extrinsics::DetectorSettings{};
  settings.family = take_option(args, "--family", settings.family);
  const std::string decimate_text = take_option(args, "--quad-decimate", "");
  if (!decimate_text.empty()) settings.quad_decimate = to_number("--quad-decimate", decimate_text, 1.0, 8.0);
  settings.threads = static_cast<int>(to_integer("--threads", take_option(args, "--threads", "1"), 1, 64));
  if (refine || no_refine) settings.refine_edges = refine;
  expect_positional(args, 1, "IMAGE");
  const std::string image_path = args[0];

  std::optional<artag_extrinsics::PinholeCamera> camera;
  const int given = !fx.empty() + !fy.empty() + !cx.empty() + !cy.empty();
  if (!info_file.empty() && given > 0) throw UsageError("give --camera-info or --fx --fy --cx --cy, not both");
  if (given > 0 && given < 4) throw UsageError("--fx, --fy, --cx and --cy go together");
  const double tag_size = tag_size_text.empty() ? 0.0 : to_number("--tag-size", tag_size_text, 1e-4, 10.0);
  if (given == 4) {
    camera = artag_extrinsics::PinholeCamera{to_number("--fx", fx, 1e-3, kMaxPixels),
                                             to_number("--fy", fy, 1e-3, kMaxPixels),
                                             to_number("--cx", cx, -kMaxPixels, kMaxPixels),
                                             to_number("--cy", cy, -kMaxPixels, kMaxPixels),
                                             {}};
  }
  std::unique_ptr<artag_extrinsics::TagDetector> detector;
  try {
    detector = std::make_unique<artag_extrinsics::TagDetector>(settings);
  } catch (const std::invalid_argument& error) {
    throw UsageError(error.what());  // an unknown --family
  }
  if (!info_file.empty()) {
    check_readable_file(info_file);
    const camera_capture::Intrinsics k = camera_capture::read_camera_info_json(info_file);
    camera = artag_extrinsics::PinholeCamera{k.fx, k.fy, k.cx, k.cy, k.d};
  }

  check_readable_file(image_path);
  const cv::Mat gray = cv::imread(image_path, cv::IMREAD_GRAYSCALE);
  if (gray.empty()) throw std::runtime_error(image_path + ": cannot read as an image (not one, or damaged)");
  const auto start = std::chrono::steady_clock::now();
  const std::vector<artag_extrinsics::TagDetection> detections = detector->detect(gray);
  const double detect_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();

  pb::DetectTagsReport report;
  report.set_image(image_path);
  report.set_width(static_cast<uint32_t>(gray.cols));
  report.set_height(static_cast<uint32_t>(gray.rows));
  report.mutable_detector()->set_family(settings.family);
  report.mutable_detector()->set_quad_decimate(settings.quad_decimate);
  report.mutable_detector()->set_refine_edges(settings.refine_edges);
  report.mutable_detector()->set_threads(static_cast<uint32_t>(settings.threads));
  report.mutable_detector()->set_quad_sigma(settings.quad_sigma);
  report.mutable_detector()->set_decode_sharpening(settings.decode_sharpening);
  report.mutable_detector()->set_max_hamming(static_cast<uint32_t>(settings.max_hamming));
  if (tag_size > 0.0) report.set_tag_size(tag_size);
  report.set_detect_ms(detect_ms);
  for (const auto& d : detections) {
    pb::DetectedTagReport* out = report.add_detections();
    out->set_id(d.id);
    out->set_family(d.family);
    for (const auto& c : d.corners) {
      pb::PixelPoint* p = out->add_corners();
      p->set_x(c.x());
      p->set_y(c.y());
    }
    out->mutable_center()->set_x(d.center.x());
    out->mutable_center()->set_y(d.center.y());
    out->set_decision_margin(d.decision_margin);
    out->set_hamming(d.hamming);
    artag_extrinsics::TagPose pose;
    if (camera && tag_size > 0.0 && artag_extrinsics::estimate_tag_pose(d, *camera, tag_size, &pose)) {
      pb::TagPoseReport* p = out->mutable_pose();
      pose_to_proto(pose.X_CameraTag, p);
      p->set_reprojection_error_px(pose.reprojection_error_px);
      p->set_view_angle_deg(pose.view_angle * 180.0 / M_PI);
      p->set_object_space_error(pose.object_space_error);
    }
  }

  if (json) {
    std::cout << to_json(report);
    return 0;
  }
  std::printf("%s: %dx%d, %d tag(s) of %s in %.1f ms\n", image_path.c_str(), gray.cols, gray.rows,
              report.detections_size(), settings.family.c_str(), detect_ms);
  std::printf("settings: %s, quad_decimate %g, refine_edges %s%s\n", preset.c_str(), settings.quad_decimate,
              settings.refine_edges ? "on" : "off",
              preset == "photo"
                  ? " (a still photo at full resolution; the service's frame-rate defaults: --settings frame)"
                  : " (the service's frame-rate defaults; small tags of a photo may be missed)");
  for (const auto& d : report.detections()) {
    std::printf("id %d  margin %.1f  corners", d.id(), d.decision_margin());
    for (const auto& c : d.corners()) std::printf(" (%.2f %.2f)", c.x(), c.y());
    if (d.has_pose()) {
      const auto& p = d.pose();
      std::printf("  t (%.4f %.4f %.4f) m  q (w %.4f x %.4f y %.4f z %.4f)  reproj %.2f px", p.translation().x(),
                  p.translation().y(), p.translation().z(), p.rotation().w(), p.rotation().x(), p.rotation().y(),
                  p.rotation().z(), p.reprojection_error_px());
    }
    std::printf("\n");
  }
  return 0;
}

}  // namespace

const Command kDetectTagsCommand = {"detect-tags",
                                    "detect AprilTags in an image file (ids, corners, margin, pose with intrinsics)",
                                    kUsage, run_detect_tags};

}  // namespace proxfusion::cli
