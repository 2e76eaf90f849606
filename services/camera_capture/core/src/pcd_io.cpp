// PCD reading lives in its own file: PCL headers are slow to compile.
#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "proxfusion/camera_capture/point_cloud.h"
#include "proxfusion/camera_capture/replay.h"
#include "proxfusion/common/pcd_header.h"

namespace proxfusion::camera_capture {

namespace {

const pcl::PCLPointField* find_field(const pcl::PCLPointCloud2& cloud, const std::string& name) {
  for (const auto& field : cloud.fields) {
    if (field.name == name) return &field;
  }
  return nullptr;
}

}  // namespace

PackedCloud read_pcd_xyzrgb(const std::string& path) {
  check_pcd_file(path);  // PCL's reader trusts the header and the file's length
  pcl::PCLPointCloud2 cloud;
  pcl::PCDReader reader;
  if (reader.read(path, cloud) < 0) throw std::runtime_error(path + ": cannot read as a PCD file");
  const pcl::PCLPointField* axes[3] = {find_field(cloud, "x"), find_field(cloud, "y"), find_field(cloud, "z")};
  for (const pcl::PCLPointField* axis : axes) {
    if (!axis || axis->datatype != pcl::PCLPointField::FLOAT32) {
      throw std::runtime_error(path + ": needs FLOAT32 fields x, y and z");
    }
  }
  const pcl::PCLPointField* color = find_field(cloud, "rgb");
  if (!color) color = find_field(cloud, "rgba");
  if (color && color->datatype != pcl::PCLPointField::FLOAT32 && color->datatype != pcl::PCLPointField::UINT32) {
    color = nullptr;  // an rgb field of another type is not PCL's packed colour: treat as absent
  }
  const size_t count = static_cast<size_t>(cloud.width) * cloud.height;
  if (cloud.point_step == 0 || cloud.data.size() < count * cloud.point_step) {
    throw std::runtime_error(path + ": data shorter than width * height * point_step");
  }
  PackedCloud out;
  out.width = cloud.width;
  out.height = cloud.height;
  out.data.resize(count * kPointStep);
  bool dense = true;
  for (size_t i = 0; i < count; ++i) {
    const uint8_t* in = cloud.data.data() + i * cloud.point_step;
    float point[4];
    for (int a = 0; a < 3; ++a) std::memcpy(&point[a], in + axes[a]->offset, sizeof(float));
    uint32_t rgb = 0;
    if (color) std::memcpy(&rgb, in + color->offset, sizeof rgb);
    rgb &= 0x00FFFFFFu;  // rgba: the alpha byte is not part of the published colour
    std::memcpy(&point[3], &rgb, sizeof rgb);
    if (!std::isfinite(point[0]) || !std::isfinite(point[1]) || !std::isfinite(point[2])) dense = false;
    std::memcpy(out.data.data() + i * kPointStep, point, kPointStep);
  }
  out.is_dense = dense;
  return out;
}

}  // namespace proxfusion::camera_capture
