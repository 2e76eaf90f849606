#pragma once
// PCD files checked before PCL reads them. PCL 1.13's reader trusts a file's header and length:
// an empty file, a photo or a truncated binary file make it read out of bounds. Every PCD reader
// of the project (perception's load_pcd, camera_capture's replay) calls check_pcd_file() first.
// No PCL here: the check is plain C++, and fuzzed as such.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace proxfusion {

/// A PCD file's header, as check_pcd_bytes() read it.
struct PcdHeader {
  std::vector<std::string> fields;
  std::vector<int> sizes;   ///< bytes per element: 1, 2, 4 or 8
  std::vector<char> types;  ///< 'F', 'I' or 'U'
  std::vector<int> counts;  ///< elements per field
  uint64_t width = 0, height = 0, points = 0;
  std::array<double, 7> viewpoint = {0, 0, 0, 1, 0, 0, 0};  ///< tx ty tz qw qx qy qz
  std::string data;                                         ///< "ascii", "binary" or "binary_compressed"
  uint64_t data_offset = 0;                                 ///< bytes before the data
  uint64_t point_step = 0;                                  ///< bytes per point
};

/// Checks that `bytes` are a PCD file PCL can read without going out of bounds: a text header
/// with known keywords, consistent FIELDS/SIZE/TYPE/COUNT, WIDTH x HEIGHT = POINTS, and as much
/// data as the header announces (binary: POINTS x point size bytes; binary_compressed: a block
/// of the announced sizes; ascii: POINTS lines). Throws std::runtime_error "PCD file 'NAME':
/// reason" otherwise (empty, not a PCD file, truncated, corrupt).
PcdHeader check_pcd_bytes(const std::string& bytes, const std::string& name);
/// check_pcd_bytes() on the file at `path` (also: missing, unreadable, not a regular file).
PcdHeader check_pcd_file(const std::string& path);

}  // namespace proxfusion
