// PCD reading and writing through PCL's PCD reader (any field layout) and writer.
#include "proxfusion/perception/pcd_io.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/exceptions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cstring>
#include <stdexcept>

namespace proxfusion::perception {

namespace {
int find_field(const pcl::PCLPointCloud2& blob, const std::string& name, uint8_t datatype) {
  for (const pcl::PCLPointField& field : blob.fields) {
    if (field.name == name && field.datatype == datatype && field.offset + 4 <= blob.point_step)
      return static_cast<int>(field.offset);
  }
  return -1;
}
}  // namespace

Cloud load_pcd(const std::string& path, Eigen::Vector3f* sensor_origin) {
  // PCL's reader trusts the header and the file's length: check both first.
  const PcdHeader header = proxfusion::check_pcd_file(path);
  pcl::PCLPointCloud2 blob;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  pcl::PCDReader reader;
  int version = 0;
  try {
    if (reader.read(path, blob, origin, orientation, version) < 0)
      throw std::runtime_error("PCD file '" + path + "': PCL cannot read it (see its message above)");
  } catch (const pcl::PCLException& error) {
    throw std::runtime_error("PCD file '" + path + "': " + error.detailedMessage());
  }
  if (blob.width != header.width || blob.height != header.height || blob.point_step != header.point_step)
    throw std::runtime_error("PCD file '" + path + "': PCL read another layout than its header says");
  const int x = find_field(blob, "x", pcl::PCLPointField::FLOAT32);
  const int y = find_field(blob, "y", pcl::PCLPointField::FLOAT32);
  const int z = find_field(blob, "z", pcl::PCLPointField::FLOAT32);
  if (x < 0 || y < 0 || z < 0) throw std::runtime_error("PCD file '" + path + "': has no FLOAT32 x, y and z");
  int rgb = find_field(blob, "rgb", pcl::PCLPointField::FLOAT32);
  if (rgb < 0) rgb = find_field(blob, "rgb", pcl::PCLPointField::UINT32);
  if (rgb < 0) rgb = find_field(blob, "rgba", pcl::PCLPointField::UINT32);
  const size_t count = static_cast<size_t>(blob.width) * blob.height;
  if (blob.data.size() < count * blob.point_step) throw std::runtime_error("PCD file '" + path + "': is truncated");
  Cloud cloud;
  cloud.width = blob.width;
  cloud.height = blob.height;
  cloud.points.resize(count);
  for (size_t i = 0; i < count; ++i) {
    const uint8_t* p = blob.data.data() + i * blob.point_step;
    CloudPoint& out = cloud.points[i];
    std::memcpy(&out.x, p + x, 4);
    std::memcpy(&out.y, p + y, 4);
    std::memcpy(&out.z, p + z, 4);
    if (rgb >= 0) {
      std::memcpy(&out.rgb, p + rgb, 4);
      out.rgb &= 0x00FFFFFFu;
    }
  }
  if (sensor_origin) *sensor_origin = origin.head<3>();
  return cloud;
}

void save_pcd(const std::string& path, const Cloud& cloud) {
  pcl::PointCloud<pcl::PointXYZRGB> out;
  out.width = cloud.width;
  out.height = cloud.height;
  out.is_dense = false;
  out.resize(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    const CloudPoint& p = cloud.points[i];
    out[i].x = p.x;
    out[i].y = p.y;
    out[i].z = p.z;
    out[i].rgba = p.rgb | 0xFF000000u;
  }
  out.width = cloud.width;
  out.height = cloud.height;
  if (pcl::io::savePCDFileBinary(path, out) < 0) throw std::runtime_error("cannot write PCD file '" + path + "'");
}

}  // namespace proxfusion::perception
