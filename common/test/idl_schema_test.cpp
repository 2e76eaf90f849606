#include "proxfusion/idlcodec/idl_schema.h"

#include <gtest/gtest.h>

namespace proxfusion::idlcodec {
namespace {

TEST(IdlSchema, ReadsModulesStructsArraysSequencesAndKeys) {
  Schema schema;
  schema.parse_text(R"(
    // comment
    #ifndef GUARD
    module pkg { module msg {
      typedef double double__3[3];
      module Thing_Constants { const uint8 A = 1; };
      struct Inner { @key string id; unsigned long long big; };
      struct Thing {
        double__3 k;
        sequence<pkg::msg::Inner> items;
        @default (value=1.0) double w;
        sequence<uint8, 10> bounded;
        string<8> name;
        boolean flags[2][4];
      };
    }; };
    #endif
  )",
                    "inline.idl");
  const StructDef* thing = schema.find("pkg::msg::Thing");
  ASSERT_NE(thing, nullptr);
  ASSERT_EQ(thing->fields.size(), 6u);
  EXPECT_EQ(thing->fields[0].type.canonical(), "double[3]");
  EXPECT_EQ(thing->fields[1].type.canonical(), "sequence<pkg::msg::Inner>");
  EXPECT_EQ(thing->fields[3].type.canonical(), "sequence<uint8,10>");
  EXPECT_EQ(thing->fields[4].type.canonical(), "string<8>");
  EXPECT_EQ(thing->fields[5].type.canonical(), "boolean[2][4]");
  const StructDef* inner = schema.find("pkg::msg::Inner");
  ASSERT_NE(inner, nullptr);
  EXPECT_TRUE(inner->keyed());
  EXPECT_EQ(inner->fields[1].type.canonical(), "uint64");
  ASSERT_EQ(schema.constants().size(), 1u);
  EXPECT_EQ(schema.constants()[0].scoped_name, "pkg::msg::Thing_Constants::A");
  EXPECT_EQ(schema.find_by_dds_name("pkg::msg::dds_::Thing_"), thing);
}

TEST(IdlSchema, UnknownTypeIsAnErrorWithFileAndLine) {
  Schema schema;
  try {
    schema.parse_text("module a {\n struct B {\n  Missing m;\n };\n};\n", "bad.idl");
    FAIL();
  } catch (const IdlError& error) {
    EXPECT_NE(std::string(error.what()).find("bad.idl:3"), std::string::npos) << error.what();
  }
}

TEST(IdlSchema, UnionsAreRejected) {
  Schema schema;
  EXPECT_THROW(schema.parse_text("module a { union U switch (long) { case 1: long x; }; };", "u.idl"), IdlError);
}

TEST(IdlSchema, LoadsTheProjectIdl) {
  const Schema schema = load_project_schema();
  EXPECT_NE(schema.find("sensor_msgs::msg::PointCloud2"), nullptr);
  EXPECT_NE(schema.find("proxfusion_msgs::msg::FingerState"), nullptr);
}

TEST(Ros2DdsName, MatchesFastddsgenTypeRos2) {
  EXPECT_EQ(ros2_dds_name("sensor_msgs::msg::Image"), "sensor_msgs::msg::dds_::Image_");
}

}  // namespace
}  // namespace proxfusion::idlcodec
