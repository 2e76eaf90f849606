// libFuzzer target: a replay recording (camera_capture's replay source, replay.h). The input is a
// folder packed as sections, each a line "==== <relative path>" followed by the file's bytes:
//
//   ==== camera_info.json
//   {"width": 32, ...}
//   ==== color.png
//   <PNG bytes>
//   ==== 000001/depth.png
//   ...
//
// The folder is written to a scratch directory, listed (ReplayFolder) and its first frames
// loaded, then handled as camera_capture publishes a frame: the intrinsics and images checked,
// camera_info, images and the point cloud made. The CRCs of PNG chunks are recomputed before the
// files are written, so that mutations reach the decoder and the checks behind it instead of
// stopping at a checksum. A std::runtime_error naming the file is the expected outcome of a bad
// recording; a crash, hang, huge allocation or sanitizer report is a bug.
// With PROXFUSION_FUZZ_WRITE_SEEDS=<dir> it writes its seeds and exits: frames the simulator
// renders (write_render_files, as `proxfusion sim-render` writes them) at 32x24, packed as above.
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "proxfusion/camera_capture/camera_capture_adapter.h"
#include "proxfusion/camera_capture/replay.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/robot_sim/render_files.h"
#include "proxfusion/robot_sim/scene.h"
#include "proxfusion/robot_sim/simulation.h"

namespace {

namespace fs = std::filesystem;
namespace cc = proxfusion::camera_capture;

const std::string kMarker = "==== ";

bool safe_name(const std::string& name) {
  if (name.empty() || name.size() > 64 || name[0] == '/' || name.find("..") != std::string::npos) return false;
  if (std::count(name.begin(), name.end(), '/') > 1) return false;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                    c == '.' || c == '-' || c == '/';
    if (!ok) return false;
  }
  return name.back() != '/';
}

struct Section {
  std::string name;
  std::string bytes;
};

std::vector<Section> unpack(const std::string& input) {
  std::vector<Section> sections;
  size_t at = input.compare(0, kMarker.size(), kMarker) == 0 ? 0 : input.find("\n" + kMarker);
  if (at == std::string::npos) return sections;
  if (at != 0) ++at;  // the newline before the first marker
  while (at != std::string::npos && at < input.size()) {
    const size_t name_end = input.find('\n', at);
    if (name_end == std::string::npos) break;
    const std::string name = input.substr(at + kMarker.size(), name_end - at - kMarker.size());
    const size_t next = input.find("\n" + kMarker, name_end);
    const size_t end = next == std::string::npos ? input.size() : next;
    sections.push_back({name, input.substr(name_end + 1, end - name_end - 1)});
    at = next == std::string::npos ? next : next + 1;
  }
  return sections;
}

std::string pack(const std::vector<Section>& sections) {
  std::string out;
  for (const Section& s : sections) {
    if (!out.empty()) out += "\n";
    out += kMarker + s.name + "\n" + s.bytes;
  }
  return out;
}

// Recomputes the CRC of every complete chunk of a PNG.
void fix_png_crcs(std::string& png) {
  static const std::string signature = "\x89PNG\r\n\x1a\n";
  if (png.compare(0, signature.size(), signature) != 0) return;
  size_t at = signature.size();
  while (at + 12 <= png.size()) {
    const auto* p = reinterpret_cast<const unsigned char*>(png.data() + at);
    const uint32_t length = (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | p[3];
    if (length > png.size() - at - 12) return;
    const uint32_t crc =
        static_cast<uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(png.data() + at + 4), length + 4));
    char* c = png.data() + at + 8 + length;
    c[0] = static_cast<char>(crc >> 24);
    c[1] = static_cast<char>(crc >> 16);
    c[2] = static_cast<char>(crc >> 8);
    c[3] = static_cast<char>(crc);
    at += 12 + length;
  }
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void render_frame(const std::string& folder, uint32_t seed, double tool_x) {
  namespace sim = proxfusion::sim;
  sim::SceneFile file = sim::load_scene_file(std::string(PROXFUSION_SOURCE_DIR) + "/deploy/scenes/cubes.textproto");
  auto* in = file.scene->mutable_camera()->mutable_intrinsics();
  in->set_width(32);
  in->set_height(24);
  in->set_fx(in->fx() / 20);
  in->set_fy(in->fy() / 20);
  sim::MeshCache meshes;
  sim::Simulation simulation(sim::build_world(file, seed, meshes), 0);
  sim::ArmCommandInput arm;
  arm.id = 1;
  arm.X_BaseTool_target = proxfusion::robot::tool_pose_pointing_down(proxfusion::Vector3(tool_x, 0.1, 0.2), 0.0);
  arm.linear_speed = 10.0;
  simulation.command_arm(arm);
  for (int k = 0; k < 100000 && simulation.in_motion(); ++k) simulation.step(0.002);
  sim::RenderFilesOptions options;
  options.frame_seed = seed;
  sim::write_render_files(simulation, folder, options);
}

void write_seeds(const std::string& dir) {
  const std::string scratch = dir + "/.render";
  fs::create_directories(scratch);
  render_frame(scratch + "/a", 1, 0.5);
  render_frame(scratch + "/b", 2, 0.6);
  const auto files = [&](const std::string& frame, const std::string& prefix, bool with_info) {
    std::vector<Section> s;
    if (with_info) s.push_back({prefix + "camera_info.json", read_file(frame + "/camera_info.json")});
    s.push_back({prefix + "color.png", read_file(frame + "/color.png")});
    s.push_back({prefix + "depth.png", read_file(frame + "/depth.png")});
    return s;
  };
  const auto write = [&](const std::string& name, const std::vector<Section>& sections) {
    std::ofstream(dir + "/" + name, std::ios::binary) << pack(sections);
  };
  // A single-frame recording: the folder itself is the frame.
  write("single_frame", files(scratch + "/a", "", true));
  // Two frame subfolders sharing the folder's camera_info.json, then a points-only PCD frame.
  std::vector<Section> two = files(scratch + "/a", "000000/", false);
  const std::vector<Section> b = files(scratch + "/b", "000001/", true);
  two.insert(two.end(), b.begin(), b.end());
  two.push_back({"camera_info.json", read_file(scratch + "/a/camera_info.json")});
  two.push_back({"points.pcd",
                 "VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\n"
                 "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n0 0 1 255\n0.1 0 1 65280\n"});
  write("two_frames_and_a_cloud", two);
  // A colour image whose header claims 30000 x 30000 (OpenCV allocated that before it looked at
  // the data; see replay_test).
  std::vector<Section> lie = files(scratch + "/a", "", true);
  for (size_t at : {size_t{16}, size_t{20}}) lie[1].bytes.replace(at, 4, std::string("\0\0\x75\x30", 4));
  write("header_claims_30000x30000", lie);
  fs::remove_all(scratch);
}

void handle(const cc::SourceFrame& frame) {
  const auto header = proxfusion::msgs::make_header(frame.stamp, "camera_color_optical_frame");
  if (!frame.has_images()) {
    (void)cc::to_point_cloud(frame.points, header);
    return;
  }
  // As CameraCaptureAdapter::publish: checked, then published.
  if (!cc::validate(frame.intrinsics).empty() || !cc::validate(frame.images, frame.intrinsics).empty()) return;
  (void)cc::to_camera_info(frame.intrinsics, header);
  (void)cc::to_image(frame.images.color, "rgb8", header);
  (void)cc::to_image(frame.images.depth, "16UC1", header);
  (void)cc::to_point_cloud(frame.images, frame.intrinsics, header);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (const char* dir = std::getenv("PROXFUSION_FUZZ_WRITE_SEEDS")) {
    write_seeds(dir);
    std::exit(0);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const fs::path root = fs::temp_directory_path() / ("proxfusion_replay_fuzz_" + std::to_string(getpid()));
  const fs::path folder = root / "recording";
  std::error_code ignored;
  fs::remove_all(folder, ignored);
  fs::create_directories(folder);
  for (Section& section : unpack(std::string(reinterpret_cast<const char*>(data), size))) {
    if (!safe_name(section.name)) continue;
    const fs::path path = folder / section.name;
    if (path.has_parent_path()) fs::create_directories(path.parent_path(), ignored);
    if (section.name.size() > 4 && section.name.compare(section.name.size() - 4, 4, ".png") == 0) {
      fix_png_crcs(section.bytes);
    }
    std::ofstream(path, std::ios::binary) << section.bytes;
  }
  try {
    const cc::ReplayFolder recording(folder.string());
    for (size_t i = 0; i < std::min<size_t>(recording.size(), 4); ++i) {
      try {
        handle(recording.load(i));
      } catch (const std::runtime_error&) {
        // an unreadable frame: the replay source drops it ("replay/bad_frame")
      }
    }
  } catch (const std::runtime_error&) {
    // not a recording
  }
  return 0;
}
