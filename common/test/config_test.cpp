#include "proxfusion/common/config.h"

#include <gtest/gtest.h>

#include <fstream>

#include "common.pb.h"
#include "perception.pb.h"

namespace proxfusion {
namespace {

std::string error_of(const std::string& text) {
  pb::ServiceSettings settings;
  try {
    ConfigFile::parse(text, "test.textproto", &settings);
  } catch (const ConfigError& error) {
    return error.what();
  }
  return {};
}

TEST(ConfigFile, AbsentFieldsKeepTheSchemaDefaults) {
  pb::ServiceSettings settings;
  ConfigFile::parse("instance: \"cam1\"\n", "test.textproto", &settings);
  EXPECT_EQ(settings.instance(), "cam1");
  EXPECT_EQ(settings.dds().participant_profile(), "lan");
  EXPECT_DOUBLE_EQ(settings.heartbeat_period_s(), 1.0);
}

TEST(ConfigFile, UnknownFieldNamesFileLineAndField) {
  const std::string error = error_of("instance: \"a\"\n\ndds {\n  domian_id: 3\n}\n");
  EXPECT_NE(error.find("test.textproto:4:"), std::string::npos) << error;
  EXPECT_NE(error.find("domian_id"), std::string::npos) << error;
}

TEST(ConfigFile, RuleViolationNamesFileLineAndField) {
  const std::string error = error_of("instance: \"a\"\ndds {\n  domain_id: 500\n}\n");
  EXPECT_NE(error.find("test.textproto:3:"), std::string::npos) << error;
  EXPECT_NE(error.find("dds.domain_id"), std::string::npos) << error;
  EXPECT_NE(error.find("<= 232"), std::string::npos) << error;
}

// Found while fuzzing the loader (tools/fuzz, target config): the text format reads "nan", "inf"
// and any bytes in a string; a field without rules took them, and a NaN pose or a topic name that
// is not UTF-8 went on into the service (and into reports, whose JSON cannot hold such text).
TEST(ConfigFile, NonFiniteNumberIsRejectedEvenWithoutRules) {
  pb::Pose pose;  // no rules on its numbers
  for (const char* text : {"translation { x: nan }\n", "translation { x: 1 y: -inf }\n", "rpy { z: infinity }\n"}) {
    SCOPED_TRACE(text);
    try {
      ConfigFile::parse(text, "pose.textproto", &pose);
      ADD_FAILURE() << "accepted";
    } catch (const ConfigError& error) {
      EXPECT_NE(std::string(error.what()).find("pose.textproto:1:"), std::string::npos) << error.what();
      EXPECT_NE(std::string(error.what()).find("must be finite"), std::string::npos) << error.what();
    }
  }
}

TEST(ConfigFile, StringThatIsNotUtf8IsRejected) {
  const std::string error = error_of("instance: \"cam\\377\"\n");
  EXPECT_NE(error.find("test.textproto:1:"), std::string::npos) << error;
  EXPECT_NE(error.find("'instance' is not valid UTF-8"), std::string::npos) << error;
  EXPECT_EQ(error_of("instance: \"cam\u00e9\"\n"), "");        // UTF-8 proper is fine
  EXPECT_NE(error_of("instance: \"\\355\\240\\200\"\n"), "");  // an encoded surrogate is not
  EXPECT_NE(error_of("instance: \"\\300\\200\"\n"), "");       // nor an overlong NUL
}

TEST(ConfigFile, NonEmptyRuleRejectsEmptyString) {
  const std::string error = error_of("instance: \"\"\n");
  EXPECT_NE(error.find("test.textproto:1:"), std::string::npos) << error;
  EXPECT_NE(error.find("'instance' must not be empty"), std::string::npos) << error;
}

TEST(ConfigFile, NonEmptyRuleRejectsAnEmptyListWithAMessage) {
  pb::ModelLibrarySpec spec;  // `model`: a repeated field that must not be empty
  std::string error;
  try {
    ConfigFile::parse("", "models.textproto", &spec);
  } catch (const ConfigError& e) {
    error = e.what();
  }
  EXPECT_NE(error.find("models.textproto"), std::string::npos) << error;
  EXPECT_NE(error.find("'model' must not be empty"), std::string::npos) << error;
}

TEST(ConfigFile, SyntaxErrorNamesLine) {
  const std::string error = error_of("instance: \"a\"\nheartbeat_period_s: fast\n");
  EXPECT_NE(error.find("test.textproto:2:"), std::string::npos) << error;
}

TEST(ConfigFile, FailNamesTheLineOfANestedField) {
  pb::ServiceSettings settings;
  const ConfigFile file =
      ConfigFile::parse("instance: \"a\"\ndds {\n  participant_profile: \"x\"\n}\n", "f", &settings);
  try {
    file.fail("dds.participant_profile", "no such profile");
    FAIL() << "fail() returned";
  } catch (const ConfigError& error) {
    EXPECT_STREQ(error.what(), "f:3:3: field 'dds.participant_profile': no such profile");
  }
}

TEST(ConfigFile, LocationOfAnAbsentFieldFallsBackToItsParent) {
  pb::ServiceSettings settings;
  const ConfigFile file = ConfigFile::parse("instance: \"a\"\ndds {\n}\n", "f", &settings);
  EXPECT_EQ(file.location("dds.domain_id"), "f:2:1");
  EXPECT_EQ(file.location("log_level"), "f");
}

TEST(ConfigFile, MissingFileIsAConfigError) {
  pb::ServiceSettings settings;
  EXPECT_THROW(ConfigFile::load("/nonexistent/config.textproto", &settings), ConfigError);
}

TEST(ResolvePath, RelativePathsAreRelativeToTheConfigFolder) {
  EXPECT_EQ(resolve_path(directory_of("/a/b/c.textproto"), "../d.xml"), "/a/b/../d.xml");
  EXPECT_EQ(resolve_path("/a", "/abs.xml"), "/abs.xml");
  EXPECT_EQ(resolve_path("", "rel.xml"), "rel.xml");
}

}  // namespace
}  // namespace proxfusion

namespace proxfusion {
namespace {

TEST(ConfigFile, OverridesReplaceScalarsAndMergeSubMessages) {
  const std::string dir = ::testing::TempDir();
  const std::string base = dir + "/base.textproto", over = dir + "/over.textproto";
  { std::ofstream(base) << "instance: \"a\"\ndds { domain_id: 3 participant_profile: \"lan\" }\n"; }
  { std::ofstream(over) << "dds { domain_id: 7 }\n"; }
  pb::ServiceSettings settings;
  ConfigFile::load(base, &settings, {over});
  EXPECT_EQ(settings.instance(), "a");
  EXPECT_EQ(settings.dds().domain_id(), 7u);
  EXPECT_EQ(settings.dds().participant_profile(), "lan");
}

TEST(ConfigFile, OverrideBreakingARuleIsRejected) {
  const std::string dir = ::testing::TempDir();
  const std::string base = dir + "/base2.textproto", over = dir + "/over2.textproto";
  { std::ofstream(base) << "instance: \"a\"\n"; }
  { std::ofstream(over) << "heartbeat_period_s: 0\n"; }
  pb::ServiceSettings settings;
  EXPECT_THROW(ConfigFile::load(base, &settings, {over}), ConfigError);
}

}  // namespace
}  // namespace proxfusion
