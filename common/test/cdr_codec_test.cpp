#include "proxfusion/idlcodec/cdr_codec.h"

#include <gtest/gtest.h>

#include "proxfusion/transport/dds_node.h"

namespace proxfusion::idlcodec {
namespace {

// The schema-driven codec and the fastddsgen-generated code must agree byte for byte on every
// type of the project: encode generic test values, decode them with the generated type support,
// re-encode with it, and decode generically again.
TEST(CdrCodec, AgreesWithGeneratedCodeForEveryProjectType) {
  const Schema schema = load_project_schema();
  size_t checked = 0;
  for (const idl::TypeInfo* type : idl::all_types()) {
    const StructDef* def = schema.find(type->cpp_name);
    ASSERT_NE(def, nullptr) << type->cpp_name << " is registered but not found by the IDL reader";
    const Value original = make_test_value(schema, *def, 7 + checked);
    const std::vector<uint8_t> bytes = encode(schema, *def, original);
    std::shared_ptr<void> typed = deserialize_sample(*type, bytes);
    ASSERT_NE(typed, nullptr) << type->cpp_name << ": generated code cannot read the generic encoding";
    const std::vector<uint8_t> again = serialize_sample(*type, typed.get());
    const Value decoded = decode(schema, *def, again);
    EXPECT_EQ(first_difference(original, decoded), "") << type->cpp_name;
    ++checked;
  }
  EXPECT_EQ(checked, schema.structs().size()) << "every IDL struct has type support";
}

TEST(CdrCodec, TruncatedPayloadIsAnError) {
  const Schema schema = load_project_schema();
  const StructDef* def = schema.find("sensor_msgs::msg::Image");
  ASSERT_NE(def, nullptr);
  std::vector<uint8_t> bytes = encode(schema, *def, make_test_value(schema, *def, 1));
  bytes.resize(bytes.size() / 2);
  EXPECT_THROW(decode(schema, *def, bytes), IdlError);
}

// Regressions (fuzz target cdr): a boolean byte other than 0 or 1 was read as true, where the
// generated code throws (a single boolean) or reads false (an array of them); and a sample with
// such a byte, a foreign encapsulation or too few bytes made the generated code throw out of a
// DataReader's take (the process ended). What a reader drops now, deserialize_sample() refuses.
TEST(CdrCodec, BooleanByteOtherThanZeroOrOneIsAnError) {
  const Schema schema = load_project_schema();
  const StructDef* def = schema.find("proxfusion_msgs::msg::FingerCalibrationRequest");
  ASSERT_NE(def, nullptr);  // string request_id, uint8 action, uint32 samples, boolean sensors[16]
  Value value = make_test_value(schema, *def, 3);
  std::vector<uint8_t> bytes = encode(schema, *def, value);
  bytes[bytes.size() - 16] = 27;  // sensors[0]
  try {
    decode(schema, *def, bytes);
    ADD_FAILURE() << "decoded";
  } catch (const IdlError& error) {
    EXPECT_NE(std::string(error.what()).find("boolean byte 27"), std::string::npos) << error.what();
  }
}

// (fuzz target cdr) The generated code keeps a NUL inside a string when it decodes and cuts the
// string there when it encodes; the codec kept it, so the two disagreed on what was sent.
TEST(CdrCodec, StringWithANulInsideIsAnError) {
  const Schema schema = load_project_schema();
  const StructDef* def = schema.find("proxfusion_msgs::msg::FingerCalibrationRequest");
  ASSERT_NE(def, nullptr);
  Value value = make_test_value(schema, *def, 3);
  value.fields[0].second.s = "abcd";  // request_id: length 5 at byte 4, "abcd" and NUL at 8
  std::vector<uint8_t> bytes = encode(schema, *def, value);
  bytes.at(9) = 0;
  EXPECT_THROW(decode(schema, *def, bytes), IdlError);
}

TEST(CdrCodec, SamplesAReaderDropsDoNotDeserialize) {
  const idl::TypeInfo& cloud_type = idl::type_info<sensor_msgs::msg::PointCloud2>();
  sensor_msgs::msg::PointCloud2 cloud;
  cloud.width(2);
  cloud.height(1);
  cloud.point_step(1);
  cloud.row_step(2);
  cloud.data().assign(2, 0);
  const std::vector<uint8_t> good = serialize_sample(cloud_type, &cloud);
  ASSERT_NE(deserialize_sample(cloud_type, good), nullptr);
  ASSERT_GT(good.size(), 8u);
  std::vector<uint8_t> bad_boolean = good;
  bad_boolean.at(good.size() - 1) = 2;  // is_dense, the last member
  std::vector<uint8_t> bad_encapsulation = good;
  bad_encapsulation.at(0) = 1;
  std::vector<uint8_t> truncated(good.begin(), good.end() - 3);
  for (const auto* bytes : {&bad_boolean, &bad_encapsulation, &truncated}) {
    std::shared_ptr<void> sample;
    EXPECT_NO_THROW(sample = deserialize_sample(cloud_type, *bytes));
    EXPECT_EQ(sample, nullptr);
  }
}

TEST(CdrCodec, TextShowsFieldsAndAbbreviatesBytes) {
  const Schema schema = load_project_schema();
  const StructDef* def = schema.find("sensor_msgs::msg::Image");
  Value value = make_test_value(schema, *def, 3);
  const std::string text = to_text(value, 4);
  EXPECT_NE(text.find("header:\n  stamp:\n    sec: "), std::string::npos) << text;
  EXPECT_NE(text.find("bytes:"), std::string::npos) << text;
}

}  // namespace
}  // namespace proxfusion::idlcodec
