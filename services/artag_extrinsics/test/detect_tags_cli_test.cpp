// `proxfusion detect-tags` as a user runs it: the real binary, its JSON parsed back into the
// report message.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <utility>

#include "artag_extrinsics.pb.h"
#include "json_print.h"
#include "proxfusion/artag_extrinsics/testing/tag_render.h"
#include "proxfusion/common/proto_geometry.h"

namespace proxfusion::artag_extrinsics {
namespace {

// Runs the CLI; returns its exit code and stdout.
int run(const std::string& arguments, std::string* out) {
  const std::string command = std::string(PROXFUSION_BIN_DIR) + "/proxfusion detect-tags " + arguments + " 2>/dev/null";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return -1;
  char buffer[4096];
  out->clear();
  size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) out->append(buffer, n);
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

pb::DetectTagsReport parse(const std::string& json) {
  pb::DetectTagsReport report;
  std::string error;
  EXPECT_TRUE(cli::from_json(json, &report, &error)) << error << "\n" << json;
  return report;
}

TEST(DetectTagsCli, PrintsEveryTagOfAReferencePhotoWithTheLibrarysCorners) {
  const std::string photo = std::string(PROXFUSION_SHARED_DATA_DIR) + "/apriltag/34085369442_304b6bafd9_c.jpg";
  std::string out;
  ASSERT_EQ(run(photo + " --quad-decimate 1 --no-refine-edges --json", &out), 0);
  const pb::DetectTagsReport report = parse(out);
  EXPECT_EQ(report.width(), 799u);
  EXPECT_EQ(report.detections_size(), 25);
  for (const auto& d : report.detections()) {
    EXPECT_EQ(d.id(), 0);
    EXPECT_EQ(d.corners_size(), 4);
    EXPECT_GT(d.decision_margin(), 0.0);
    EXPECT_FALSE(d.has_pose());  // no intrinsics, no size
  }
  // Line 1 of the library's expected corners for this photo.
  bool found = false;
  for (const auto& d : report.detections()) {
    if (std::abs(d.corners(0).x() - 7.1998) < 0.01 && std::abs(d.corners(0).y() - 367.7382) < 0.01) {
      found = std::abs(d.corners(2).x() - 21.8467) < 0.01 && std::abs(d.corners(2).y() - 388.8047) < 0.01;
    }
  }
  EXPECT_TRUE(found) << out;
}

TEST(DetectTagsCli, GivesThePoseWithIntrinsicsFromACameraInfoFileAndATagSize) {
  char dir_template[] = "/tmp/detect_tags_cli_XXXXXX";
  const std::string dir = mkdtemp(dir_template);
  Isometry3 X = Isometry3::Identity();
  X.linear() =
      (Eigen::AngleAxisd(M_PI, Vector3::UnitX()) * Eigen::AngleAxisd(0.3, Vector3::UnitY())).toRotationMatrix();
  X.translation() = Vector3(0.04, -0.02, 0.8);
  const cv::Mat rgb = testing::render_tag(testing::TagTarget{}, X, PinholeCamera{});
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  ASSERT_TRUE(cv::imwrite(dir + "/color.png", bgr));
  std::ofstream(dir + "/camera_info.json")
      << R"({"width": 640, "height": 480, "fx": 570.3, "fy": 570.3, "cx": 319.5, "cy": 239.5})";
  std::string out;
  ASSERT_EQ(run(dir + "/color.png --camera-info " + dir + "/camera_info.json --tag-size 0.06 --json", &out), 0);
  const pb::DetectTagsReport report = parse(out);
  ASSERT_EQ(report.detections_size(), 1);
  const auto& pose = report.detections(0).pose();
  EXPECT_NEAR(pose.translation().x(), 0.04, 0.002);
  EXPECT_NEAR(pose.translation().y(), -0.02, 0.002);
  EXPECT_NEAR(pose.translation().z(), 0.8, 0.005);
  const Quaternion q = to_eigen(pose.rotation());
  EXPECT_LT(rotation_angle_between(q.toRotationMatrix(), X.linear()), 2.0 * M_PI / 180.0);
  // The same with the intrinsics as flags, in text form.
  ASSERT_EQ(run(dir + "/color.png --fx 570.3 --fy 570.3 --cx 319.5 --cy 239.5 --tag-size 0.06", &out), 0);
  EXPECT_NE(out.find("id 0"), std::string::npos) << out;
  EXPECT_NE(out.find(" t ("), std::string::npos) << out;
  std::system(("rm -rf '" + dir + "'").c_str());
}

// A still photo: by default every tag the library's own test finds (47 of 47 in the three
// reference photos); the service's frame-rate settings, asked for, find fewer.
TEST(DetectTagsCli, FindsEveryTagOfTheReferencePhotosWithItsPhotoSettings) {
  const std::string dir = std::string(PROXFUSION_SHARED_DATA_DIR) + "/apriltag/";
  const std::pair<const char*, int> photos[] = {
      {"33369213973_9d9bb4cc96_c", 12}, {"34085369442_304b6bafd9_c", 25}, {"34139872896_defdb2f8d9_c", 10}};
  int frame_total = 0;
  for (const auto& [name, expected] : photos) {
    std::string out;
    ASSERT_EQ(run(dir + name + ".jpg --json", &out), 0);
    const pb::DetectTagsReport report = parse(out);
    EXPECT_EQ(report.detections_size(), expected) << name;
    EXPECT_DOUBLE_EQ(report.detector().quad_decimate(), 1.0);
    EXPECT_FALSE(report.detector().refine_edges());
    ASSERT_EQ(run(dir + name + ".jpg --settings frame --json", &out), 0);
    const pb::DetectTagsReport frame = parse(out);
    EXPECT_DOUBLE_EQ(frame.detector().quad_decimate(), 1.5);
    frame_total += frame.detections_size();
  }
  EXPECT_LT(frame_total, 47);
  std::string out;
  ASSERT_EQ(run(dir + photos[0].first + ".jpg", &out), 0);
  EXPECT_NE(out.find("settings: photo, quad_decimate 1, refine_edges off"), std::string::npos) << out;
}

TEST(DetectTagsCli, RefusesHalfGivenIntrinsicsAnUnknownFamilyAndAMissingImage) {
  const std::string photo = std::string(PROXFUSION_SHARED_DATA_DIR) + "/apriltag/34085369442_304b6bafd9_c.jpg";
  std::string out;
  EXPECT_NE(run(photo + " --fx 500", &out), 0);
  EXPECT_NE(run(photo + " --family tag99h99", &out), 0);
  EXPECT_NE(run("/nonexistent.png", &out), 0);
  EXPECT_EQ(run("", &out), 2);
}

}  // namespace
}  // namespace proxfusion::artag_extrinsics
