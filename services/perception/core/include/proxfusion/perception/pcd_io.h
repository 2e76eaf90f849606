#pragma once
// PCD files through PCL's reader and writer (in a .cpp of its own, so only it pays for pcl/io).
#include <string>

#include "proxfusion/common/pcd_header.h"
#include "proxfusion/perception/cloud.h"

namespace proxfusion::perception {

/// Reads x y z (and rgb or rgba when present) of any PCD (ascii, binary, binary_compressed),
/// keeping width/height. `sensor_origin` receives the VIEWPOINT position. Throws
/// std::runtime_error naming the file and the reason (proxfusion::check_pcd_file() runs first).
Cloud load_pcd(const std::string& path, Eigen::Vector3f* sensor_origin = nullptr);
/// Writes x y z rgb, binary.
void save_pcd(const std::string& path, const Cloud& cloud);

}  // namespace proxfusion::perception
