#include "proxfusion/camera_capture/replay.h"

#include <google/protobuf/util/json_util.h>
#include <sys/stat.h>

#include <dirent.h>
#include <algorithm>
#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "camera.pb.h"

namespace proxfusion::camera_capture {

namespace {

bool is_file(const std::string& path) {
  struct stat info {};
  return stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode);
}

bool is_folder(const std::string& path) {
  struct stat info {};
  return stat(path.c_str(), &info) == 0 && S_ISDIR(info.st_mode);
}

std::vector<std::string> sorted_names(const std::string& folder) {
  std::vector<std::string> names;
  DIR* dir = opendir(folder.c_str());
  if (!dir) throw std::runtime_error(folder + ": cannot open folder");
  while (const dirent* entry = readdir(dir)) {
    const std::string name = entry->d_name;
    if (name != "." && name != "..") names.push_back(name);
  }
  closedir(dir);
  std::sort(names.begin(), names.end());
  return names;
}

// Width and height in a PNG's header (IHDR), read before anything is decoded: OpenCV allocates
// what the header claims (2.7 GB for a 100-byte file saying 30000 x 30000) before it finds out
// that the data is not there. Throws naming the file when it is not a PNG.
std::pair<uint32_t, uint32_t> png_size(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char head[24] = {};
  in.read(reinterpret_cast<char*>(head), sizeof head);
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (!in || std::memcmp(head, kSignature, 8) != 0 || std::memcmp(head + 12, "IHDR", 4) != 0) {
    throw std::runtime_error(path + ": not a PNG file");
  }
  const auto be32 = [](const unsigned char* p) {
    return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
  };
  return {be32(head + 16), be32(head + 20)};
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

Intrinsics read_camera_info_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read");
  std::stringstream text;
  text << in.rdbuf();
  pb::CameraIntrinsics message;
  google::protobuf::util::JsonParseOptions options;
  // A newer writer may add fields; the values this reader needs are checked below.
  options.ignore_unknown_fields = true;
  const auto status = google::protobuf::util::JsonStringToMessage(text.str(), &message, options);
  if (!status.ok()) throw std::runtime_error(path + ": not a CameraIntrinsics JSON: " + status.ToString());
  Intrinsics k;
  k.width = message.width();
  k.height = message.height();
  k.fx = message.fx();
  k.fy = message.fy();
  k.cx = message.cx();
  k.cy = message.cy();
  k.depth_scale = message.depth_scale();
  k.distortion_model = message.distortion_model();
  k.d.assign(message.d().begin(), message.d().end());
  const std::string problem = validate(k);
  if (!problem.empty()) throw std::runtime_error(path + ": " + problem);
  return k;
}

RgbdImage read_rgbd_pngs(const std::string& color_path, const std::string& depth_path) {
  // PNG only: cv::imread would take any format it knows under that name.
  (void)png_size(color_path);
  (void)png_size(depth_path);
  RgbdImage images;
  cv::Mat color = cv::imread(color_path, cv::IMREAD_UNCHANGED);
  if (color.empty()) throw std::runtime_error(color_path + ": cannot read as an image");
  if (color.depth() != CV_8U) throw std::runtime_error(color_path + ": colour must be 8 bits per channel");
  // OpenCV decodes to B G R (A); the published colour is R G B.
  switch (color.channels()) {
    case 1:
      cv::cvtColor(color, images.color, cv::COLOR_GRAY2RGB);
      break;
    case 3:
      cv::cvtColor(color, images.color, cv::COLOR_BGR2RGB);
      break;
    case 4:
      cv::cvtColor(color, images.color, cv::COLOR_BGRA2RGB);
      break;
    default:
      throw std::runtime_error(color_path + ": unsupported channel count");
  }
  images.depth = cv::imread(depth_path, cv::IMREAD_UNCHANGED);
  if (images.depth.empty()) throw std::runtime_error(depth_path + ": cannot read as an image");
  if (images.depth.type() != CV_16UC1) {
    throw std::runtime_error(depth_path + ": depth must be a 16-bit single-channel PNG (millimetres)");
  }
  return images;
}

ReplayFolder::ReplayFolder(const std::string& path) : path_(path) {
  if (!is_folder(path)) throw std::runtime_error(path + ": replay path is not a folder");
  if (is_file(path + "/color.png")) entries_.push_back({Entry::Kind::kImages, path});
  const std::vector<std::string> names = sorted_names(path);
  for (const std::string& name : names) {
    const std::string full = path + "/" + name;
    if (is_folder(full) && is_file(full + "/color.png")) entries_.push_back({Entry::Kind::kImages, full});
  }
  for (const std::string& name : names) {
    const std::string full = path + "/" + name;
    if (ends_with(name, ".pcd") && is_file(full)) entries_.push_back({Entry::Kind::kPcd, full});
  }
  if (entries_.empty()) {
    throw std::runtime_error(path + ": no frame (no color.png here or in a subfolder, no *.pcd)");
  }
}

SourceFrame ReplayFolder::load(size_t index) const {
  const Entry& entry = entries_.at(index);
  SourceFrame frame;
  frame.sequence = static_cast<uint32_t>(index);
  frame.origin = entry.path;
  if (entry.kind == Entry::Kind::kPcd) {
    frame.points = read_pcd_xyzrgb(entry.path);
    return frame;
  }
  const std::string own_info = entry.path + "/camera_info.json";
  const std::string shared_info = path_ + "/camera_info.json";
  if (is_file(own_info)) {
    frame.intrinsics = read_camera_info_json(own_info);
  } else if (is_file(shared_info)) {
    frame.intrinsics = read_camera_info_json(shared_info);
  } else {
    throw std::runtime_error(entry.path + ": no camera_info.json (here or in " + path_ + ")");
  }
  for (const char* name : {"/color.png", "/depth.png"}) {
    const auto [width, height] = png_size(entry.path + name);
    if (width != frame.intrinsics.width || height != frame.intrinsics.height) {
      throw std::runtime_error(entry.path + name + ": is " + std::to_string(width) + "x" + std::to_string(height) +
                               ", camera_info.json says " + std::to_string(frame.intrinsics.width) + "x" +
                               std::to_string(frame.intrinsics.height));
    }
  }
  frame.images = read_rgbd_pngs(entry.path + "/color.png", entry.path + "/depth.png");
  const std::string problem = validate(frame.images, frame.intrinsics);
  if (!problem.empty()) throw std::runtime_error(entry.path + ": " + problem);
  return frame;
}

}  // namespace proxfusion::camera_capture
