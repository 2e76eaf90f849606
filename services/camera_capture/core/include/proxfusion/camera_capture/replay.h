#pragma once
// Recorded frames from a folder, in the format `proxfusion sim-render` writes one frame in:
//
//   <frame>/color.png          8-bit RGB (RGBA and grey are converted; 16-bit colour is refused)
//   <frame>/depth.png          16-bit single channel, millimetres (depth_scale), 0 = no return
//   <frame>/camera_info.json   proxfusion.pb.CameraIntrinsics in Protobuf's JSON mapping
//
// A replay folder holds frames in one of these ways, all allowed together:
//   - the folder itself is a frame (it has color.png): a single-frame recording, first;
//   - each subfolder with a color.png is a frame, in lexicographic order of the subfolder names
//     (name them 000000, 000001, ... ); a subfolder without camera_info.json uses the one of the
//     replay folder itself;
//   - each *.pcd file in the folder is a points-only frame (x y z FLOAT32 and, when present,
//     rgb or rgba), in lexicographic order after the image frames; published on the points topic
//     only. Organized PCD files stay organized.
// Anything else in the folder is ignored. Both images must be PNG files of camera_info's size;
// their headers are checked before anything is decoded.
#include <string>
#include <vector>

#include "proxfusion/camera_capture/rgbd.h"

namespace proxfusion::camera_capture {

/// Reads camera_info.json. Throws std::runtime_error naming the file on a read, JSON or value error.
Intrinsics read_camera_info_json(const std::string& path);
/// Reads color.png and depth.png. Throws std::runtime_error naming the file.
RgbdImage read_rgbd_pngs(const std::string& color_path, const std::string& depth_path);
/// Reads a PCD file into the XYZRGB layout (colour 0 when the file has none). Throws std::runtime_error.
PackedCloud read_pcd_xyzrgb(const std::string& path);

class ReplayFolder {
 public:
  /// Lists the frames of `path`. Throws std::runtime_error naming the folder when it is not a
  /// folder or holds no frame.
  explicit ReplayFolder(const std::string& path);

  size_t size() const { return entries_.size(); }
  const std::string& path() const { return path_; }
  /// Loads frame `index` (sequence = index, stamp 0: the source stamps it). Throws
  /// std::runtime_error naming the file when the frame is unreadable or inconsistent.
  SourceFrame load(size_t index) const;

 private:
  struct Entry {
    enum class Kind { kImages, kPcd } kind;
    std::string path;  // the frame folder, or the .pcd file
  };
  std::string path_;
  std::vector<Entry> entries_;
};

}  // namespace proxfusion::camera_capture
