#pragma once
// AprilTag detection (libapriltag) on grey images, and the tag frame convention of the project.
//
// Tag frame (what every X_?Tag in the project means, and what the simulator renders against):
// origin at the tag centre; +x along the printed image's rightward direction (increasing column
// of the bitmap tag_bitmap() returns, row 0 at the top); +y along the printed image's upward
// direction (decreasing row); +z = x × y, out of the printed face towards a camera that sees it.
// libapriltag's own pose frame has +y down and +z into the tag; tag_pose.h converts.
#include <Eigen/Core>
#include <array>
#include <memory>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

namespace proxfusion::artag_extrinsics {

struct DetectorSettings {
  std::string family = "tag36h11";
  /// Quad search on an image decimated by this factor; corners are then refined at full
  /// resolution (refine_edges). 1.5: 4 ms instead of 21 ms per 640x480 frame, the same pose
  /// accuracy at 1 m, and the 6 cm tag still found at 1.5 m (README "Figures").
  double quad_decimate = 1.5;
  double quad_sigma = 0.0;  ///< px of Gaussian blur before quad detection
  bool refine_edges = true;
  double decode_sharpening = 0.25;
  int max_hamming = 2;  ///< bit errors corrected
  int threads = 1;
};

/// One detected tag, in libapriltag's pixel convention: pixel (i, j) covers [i, i+1] x [j, j+1],
/// so its centre is at (i + 0.5, j + 0.5). (OpenCV and ROS put pixel centres at integers; see
/// kLibraryPixelOffset.)
struct TagDetection {
  int id = -1;
  std::string family;
  /// The four corners of the black square in the library's order: counter-clockwise as seen in
  /// the image, starting at the tag's bottom-left in its upright orientation (bottom-left,
  /// bottom-right, top-right, top-left of the printed image).
  std::array<Eigen::Vector2d, 4> corners;
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double decision_margin = 0.0;
  int hamming = 0;
};

/// Add this to a libapriltag pixel coordinate to get the OpenCV / ROS one (pixel centres at
/// integer coordinates, the convention of CameraInfo's cx, cy).
constexpr double kLibraryPixelOffset = -0.5;

class TagDetector {
 public:
  /// Throws std::invalid_argument for an unknown family or out-of-range settings.
  explicit TagDetector(const DetectorSettings& settings);
  ~TagDetector();
  TagDetector(const TagDetector&) = delete;
  TagDetector& operator=(const TagDetector&) = delete;

  /// Every tag of the family in `gray` (CV_8UC1, any step), in the library's order.
  std::vector<TagDetection> detect(const cv::Mat& gray);
  const DetectorSettings& settings() const { return settings_; }

 private:
  struct Impl;
  DetectorSettings settings_;
  std::unique_ptr<Impl> impl_;
};

/// Families this build knows (libapriltag's names).
std::vector<std::string> tag_families();

/// Geometry of a family's bitmap: `total_width` cells across the bitmap, `width_at_border`
/// across the black square (tag36h11: 10 and 8; the black square is what `tag_size` measures).
struct TagLayout {
  int total_width = 0;
  int width_at_border = 0;
  bool reversed_border = false;
};
TagLayout tag_layout(const std::string& family);

/// The printed tag as libapriltag draws it (apriltag_to_image): total_width x total_width,
/// CV_8UC1, 0 black and 255 white, row 0 at the top. Throws std::invalid_argument for an
/// unknown family or id.
cv::Mat tag_bitmap(const std::string& family, int id);

}  // namespace proxfusion::artag_extrinsics
