// The perception commands of the `proxfusion` CLI, run as a user runs them; their JSON is read
// back through the report messages it was written from.
#include <gtest/gtest.h>

#include <array>
#include <cctype>
#include <cstdio>
#include <fstream>

#include "json_print.h"
#include "perception.pb.h"
#include "proxfusion/perception/model_library.h"

namespace proxfusion::perception {
namespace {

const std::string kData = std::string(PROXFUSION_SHARED_DATA_DIR) + "/pcl/";

struct CommandResult {
  int status = -1;
  std::string out;
};

CommandResult run(const std::string& arguments) {
  CommandResult result;
  const std::string command = std::string(PROXFUSION_BIN_DIR) + "/proxfusion " + arguments + " 2>/dev/null";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) result.out.append(buffer.data(), n);
  const int status = pclose(pipe);
  result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

template <class Message>
Message parse(const std::string& json) {
  Message message;
  std::string error;
  EXPECT_TRUE(cli::from_json(json, &message, &error)) << error << "\n" << json.substr(0, 400);
  return message;
}

TEST(Cli, SegmentPrintsThePlaneAndEveryObjectAsJson) {
  const CommandResult r =
      run("segment " + kData + "milk_cartoon_all_small_clorox.pcd --json --models " + PERCEPTION_MODELS_FILE);
  ASSERT_EQ(r.status, 0) << r.out;
  // For people and jq: a plural list, counts as numbers.
  EXPECT_NE(r.out.find("\"objects\": ["), std::string::npos) << r.out.substr(0, 400);
  const size_t count = r.out.find("\"finite_points\": ");
  ASSERT_NE(count, std::string::npos) << r.out.substr(0, 400);
  EXPECT_TRUE(std::isdigit(static_cast<unsigned char>(r.out[count + 17]))) << r.out.substr(count, 40);
  const auto report = parse<pb::SegmentReport>(r.out);
  EXPECT_TRUE(report.plane_found());
  ASSERT_EQ(report.plane().coefficients_size(), 4);
  EXPECT_GT(report.plane().inlier_count(), 100000u);
  EXPECT_EQ(report.width(), 640u);
  ASSERT_GE(report.object_size(), 3);
  int cartons = 0;
  for (const pb::ObjectReport& o : report.object()) {
    EXPECT_GT(o.point_count(), 0u);
    EXPECT_GT(o.extent().x(), 0.0);
    if (o.label() == "milk_carton") {
      ++cartons;
      EXPECT_GT(o.confidence(), 0.5);
      EXPECT_TRUE(o.has_pose());
      EXPECT_NEAR(o.centroid().z(), 0.774, 0.02);  // the cloud's own frame
    }
  }
  EXPECT_EQ(cartons, 1);
}

TEST(Cli, RecognizePrintsEachInstanceWithItsPoseAndSupport) {
  const CommandResult r =
      run("recognize --model " + kData + "milk.pcd --scene " + kData + "milk_cartoon_all_small_clorox.pcd --json");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("\"instances\": ["), std::string::npos) << r.out.substr(0, 400);
  const auto report = parse<pb::RecognizeReport>(r.out);
  ASSERT_EQ(report.instance_size(), 1);
  const pb::InstanceReport& milk = report.instance(0);
  EXPECT_EQ(milk.label(), "milk");
  EXPECT_LT(std::abs(milk.translation().x()) + std::abs(milk.translation().y()) + std::abs(milk.translation().z()),
            0.01);
  EXPECT_NEAR(std::abs(milk.rotation().w()), 1.0, 1e-3);
  EXPECT_GE(milk.correspondences(), 5u);
  EXPECT_GT(report.scene_keypoints(), 100u);
}

TEST(Cli, BuildModelsWritesALibraryTheServiceCanLoad) {
  const std::string dir = ::testing::TempDir();
  std::ofstream(dir + "/models.textproto") << "model { name: \"block\" box { x: 0.05 y: 0.03 z: 0.02 } }\n"
                                              "view_azimuths: 4\n";
  const CommandResult r = run("build-models --spec " + dir + "/models.textproto --out " + dir + "/models.pb");
  ASSERT_EQ(r.status, 0) << r.out;
  const ModelLibrary library = load_library(dir + "/models.pb");
  ASSERT_EQ(library.models.size(), 1u);
  EXPECT_EQ(library.models[0].name, "block");
  EXPECT_EQ(library.models[0].views, 8);  // 4 azimuths x the 2 default elevations
}

TEST(Cli, BadInputIsAnErrorNotACrash) {
  EXPECT_NE(run("segment /nonexistent.pcd --json").status, 0);
  EXPECT_NE(run("recognize --model /nonexistent.pcd --scene /nonexistent.pcd").status, 0);
  const std::string dir = ::testing::TempDir();
  std::ofstream(dir + "/bad_models.textproto") << "model { name: \"nothing\" }\n";
  const CommandResult r = run("build-models --spec " + dir + "/bad_models.textproto --out " + dir + "/bad.pb");
  EXPECT_NE(r.status, 0);
}

}  // namespace
}  // namespace proxfusion::perception
