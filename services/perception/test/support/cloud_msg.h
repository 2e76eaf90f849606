#pragma once
// Core clouds as the PointCloud2 camera_capture publishes: x y z FLOAT32 at 0 4 8, rgb packed as
// PCL does (FLOAT32) at 12, point_step 16, organized, NaN where depth is missing.
#include <cstring>
#include <string>

#include "proxfusion/msgs/convert.h"
#include "proxfusion/perception/cloud.h"
#include "proxfusion_idl_types.h"

namespace proxfusion::perception::testing {

inline sensor_msgs::msg::PointCloud2 to_point_cloud2(const Cloud& cloud, StampNs stamp,
                                                     const std::string& frame = "camera_color_optical_frame") {
  sensor_msgs::msg::PointCloud2 msg;
  msg.header(msgs::make_header(stamp, frame));
  msg.width(cloud.width);
  msg.height(cloud.height);
  const char* names[] = {"x", "y", "z", "rgb"};
  for (uint32_t i = 0; i < 4; ++i) {
    sensor_msgs::msg::PointField f;
    f.name(names[i]);
    f.offset(4 * i);
    f.datatype(7);  // FLOAT32
    f.count(1);
    msg.fields().push_back(f);
  }
  msg.point_step(16);
  msg.row_step(16 * cloud.width);
  msg.is_bigendian(false);
  msg.is_dense(false);
  msg.data().resize(cloud.points.size() * 16);
  std::memcpy(msg.data().data(), cloud.points.data(), msg.data().size());
  return msg;
}

}  // namespace proxfusion::perception::testing
