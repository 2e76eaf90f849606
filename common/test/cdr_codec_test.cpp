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
