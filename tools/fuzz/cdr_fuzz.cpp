// libFuzzer target: a malformed sample on the wire. The first byte picks one of the project's IDL
// types (idl::all_types(), in IDL order), the rest is the serialized payload with its 4-byte
// encapsulation header, as a DataReader gets it. The bytes go through:
//   1. the decoding a DdsNode reader does (the generated type support, behind the guard of
//      dds_node.cpp that turns a sample that does not decode into a drop);
//   2. what the subscribing services do with a decoded sample: the checks of
//      proxfusion/msgs/validate.h and the adapters' conversions (camera_capture's RgbdFrame,
//      perception's PointCloud2, poses);
//   3. the schema-driven codec (`proxfusion echo`, contract tests): decode, print, encode and
//      decode again to the same value; when both decoders accept the bytes, both must re-encode
//      them to the same bytes.
// With PROXFUSION_FUZZ_WRITE_SEEDS=<dir> it writes its seeds (a valid sample of every type, and
// consistent images, clouds and camera infos) to <dir> and exits.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "proxfusion/camera_capture/camera_capture_adapter.h"
#include "proxfusion/camera_capture/point_cloud.h"
#include "proxfusion/idlcodec/cdr_codec.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/msgs/validate.h"
#include "proxfusion/perception/adapter.h"
#include "proxfusion/transport/dds_node.h"
#include "proxfusion_idl_types.h"

namespace {

namespace pf = proxfusion;
namespace ic = proxfusion::idlcodec;

const ic::Schema& schema() {
  static const ic::Schema s = ic::load_project_schema();
  return s;
}

ic::Value* field(ic::Value& value, const std::string& name) {
  for (auto& [n, v] : value.fields) {
    if (n == name) return &v;
  }
  return nullptr;
}

template <class T>
void check(const T&) {}

void check(const sensor_msgs::msg::Image& image) { (void)pf::msgs::validate_image(image); }

void check(const sensor_msgs::msg::CameraInfo& info) {
  if (!pf::msgs::validate_camera_info(info).empty()) return;
  (void)pf::camera_capture::validate(pf::camera_capture::to_intrinsics(info, 0.001));
}

void check(const sensor_msgs::msg::PointCloud2& cloud) {
  pf::perception::Cloud out;
  (void)pf::perception::from_point_cloud2(cloud, &out);  // perception's subscription
  static const char* const kRequired[] = {"x", "y", "z", nullptr};
  (void)pf::msgs::validate_point_cloud(cloud, kRequired);  // the coordinator's
}

void check(const proxfusion_msgs::msg::RgbdFrame& frame) {
  namespace cc = pf::camera_capture;
  if (!cc::check_rgbd_frame(frame).empty()) return;
  const cc::SourceFrame source = cc::to_source_frame(frame);
  if (!cc::validate(source.intrinsics).empty()) return;
  if (!cc::validate(source.images, source.intrinsics).empty()) return;
  (void)cc::to_point_cloud(source.images, source.intrinsics, pf::msgs::make_header(source.stamp, "camera"));
}

void check(const geometry_msgs::msg::TransformStamped& t) {
  if (pf::msgs::is_valid(t.transform())) (void)pf::msgs::to_eigen(t.transform());
  (void)pf::msgs::to_stamp(t.header().stamp());
}

void check(const geometry_msgs::msg::Pose& pose) {
  if (pf::msgs::is_valid(pose)) (void)pf::msgs::to_eigen(pose);
}

template <class T>
void check_as(const pf::idl::TypeInfo& type, const void* sample) {
  if (&type == &pf::idl::type_info<T>()) check(*static_cast<const T*>(sample));
}

void check_sample(const pf::idl::TypeInfo& type, const void* sample) {
  check_as<sensor_msgs::msg::Image>(type, sample);
  check_as<sensor_msgs::msg::CameraInfo>(type, sample);
  check_as<sensor_msgs::msg::PointCloud2>(type, sample);
  check_as<proxfusion_msgs::msg::RgbdFrame>(type, sample);
  check_as<geometry_msgs::msg::TransformStamped>(type, sample);
  check_as<geometry_msgs::msg::Pose>(type, sample);
}

void write_seed(const std::string& dir, const std::string& name, size_t type_index, const std::vector<uint8_t>& bytes) {
  std::ofstream out(dir + "/" + name, std::ios::binary);
  out.put(static_cast<char>(type_index));
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

size_t index_of(const pf::idl::TypeInfo& type) {
  const auto& types = pf::idl::all_types();
  for (size_t i = 0; i < types.size(); ++i) {
    if (types[i] == &type) return i;
  }
  std::abort();
}

template <class T>
void write_typed_seed(const std::string& dir, const std::string& name, const T& sample) {
  const pf::idl::TypeInfo& type = pf::idl::type_info<T>();
  write_seed(dir, name, index_of(type), pf::serialize_sample(type, &sample));
}

sensor_msgs::msg::Image image(uint32_t width, uint32_t height, const std::string& encoding, uint32_t bpp) {
  sensor_msgs::msg::Image m;
  m.width(width);
  m.height(height);
  m.encoding(encoding);
  m.step(width * bpp);
  m.data().assign(static_cast<size_t>(width) * height * bpp, 7);
  m.header().frame_id("camera_color_optical_frame");
  return m;
}

void write_seeds(const std::string& dir) {
  const auto& types = pf::idl::all_types();
  for (size_t i = 0; i < types.size(); ++i) {
    const ic::StructDef* def = schema().find(types[i]->cpp_name);
    if (!def) std::abort();
    ic::Value value = ic::make_test_value(schema(), *def, i + 1);
    if (types[i]->cpp_name == "sensor_msgs::msg::Image") {
      const auto bytes = static_cast<uint32_t>(field(value, "data")->bytes.size());
      field(value, "encoding")->s = "mono8";
      field(value, "width")->u = bytes;
      field(value, "height")->u = 1;
      field(value, "step")->u = bytes;
      field(value, "is_bigendian")->u = 0;
    }
    write_seed(dir, "sample_" + std::to_string(i), i, ic::encode(schema(), *def, value));
  }
  write_typed_seed(dir, "image_rgb8", image(4, 2, "rgb8", 3));
  write_typed_seed(dir, "image_depth", image(4, 2, "16UC1", 2));
  sensor_msgs::msg::CameraInfo info;
  info.width(4);
  info.height(2);
  info.k({570.3, 0, 1.5, 0, 570.3, 0.5, 0, 0, 1});
  info.distortion_model("plumb_bob");
  info.d({0.1, -0.2, 0, 0, 0});
  write_typed_seed(dir, "camera_info", info);
  sensor_msgs::msg::PointCloud2 cloud;
  std::vector<sensor_msgs::msg::PointField> fields(4);
  const char* names[] = {"x", "y", "z", "rgb"};
  for (uint32_t k = 0; k < 4; ++k) {
    fields[k].name(names[k]);
    fields[k].offset(4 * k);
    fields[k].datatype(7);
    fields[k].count(1);
  }
  cloud.fields(fields);
  cloud.width(3);
  cloud.height(1);
  cloud.point_step(16);
  cloud.row_step(48);
  cloud.data().assign(48, 0);
  write_typed_seed(dir, "cloud_xyzrgb", cloud);
  cloud.point_step(20);
  cloud.row_step(60);
  cloud.data().assign(60, 1);
  write_typed_seed(dir, "cloud_strided", cloud);
  proxfusion_msgs::msg::RgbdFrame frame;
  frame.camera_info(info);
  frame.color(image(4, 2, "rgb8", 3));
  frame.depth(image(4, 2, "16UC1", 2));
  write_typed_seed(dir, "rgbd_frame", frame);
  geometry_msgs::msg::TransformStamped transform;
  transform.header().frame_id("base");
  transform.child_frame_id("camera");
  transform.transform().rotation().w(1.0);
  write_typed_seed(dir, "transform", transform);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  (void)schema();
  if (const char* dir = std::getenv("PROXFUSION_FUZZ_WRITE_SEEDS")) {
    write_seeds(dir);
    std::exit(0);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const auto& types = pf::idl::all_types();
  const pf::idl::TypeInfo& type = *types[data[0] % types.size()];
  const std::vector<uint8_t> payload(data + 1, data + size);

  // Null when the reader drops the sample as undecodable (and counts it as malformed/<topic>).
  const std::shared_ptr<void> sample = pf::deserialize_sample(type, payload);
  if (sample) check_sample(type, sample.get());

  const ic::StructDef* def = schema().find(type.cpp_name);
  if (!def) std::abort();
  ic::Value value;
  try {
    value = ic::decode(schema(), *def, payload);
  } catch (const ic::IdlError&) {
    return 0;
  }
  (void)ic::to_text(value);
  const std::vector<uint8_t> encoded = ic::encode(schema(), *def, value);
  const ic::Value again = ic::decode(schema(), *def, encoded);
  const std::string difference = ic::first_difference(value, again);
  if (!difference.empty()) {
    std::fprintf(stderr, "cdr_fuzz: %s: encode + decode changes the value: %s\n", type.cpp_name.c_str(),
                 difference.c_str());
    std::abort();
  }
  if (sample) {
    const std::vector<uint8_t> generated = pf::serialize_sample(type, sample.get());
    if (generated != encoded) {
      std::fprintf(stderr, "cdr_fuzz: %s: the generated code and the schema codec decode these bytes differently\n",
                   type.cpp_name.c_str());
      for (const auto* bytes : {&generated, &encoded}) {
        for (uint8_t b : *bytes) std::fprintf(stderr, "%02x", b);
        std::fprintf(stderr, "\n");
      }
      std::abort();
    }
  }
  return 0;
}
