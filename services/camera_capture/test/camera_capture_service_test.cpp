// The real camera_capture executable over loopback DDS: replaying a recorded folder, refusing an
// absent OpenNI2 device and an unknown source at start-up.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <cstdlib>

#include <fstream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "proxfusion/msgs/convert.h"
#include "proxfusion/testing/test_system.h"
#include "proxfusion/topics.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion {
namespace {

using namespace std::chrono_literals;
using testing::TestSystem;

std::string read_log(const TestSystem& system, const std::string& name) {
  std::ifstream in(system.log_dir() + "/" + name + ".log");
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Two frames in the sim-render layout, as subfolders.
std::string write_recording(const TestSystem& system) {
  const std::string root = system.log_dir() + "/recording";
  mkdir(root.c_str(), 0755);
  std::ofstream(root + "/camera_info.json")
      << R"({"width": 160, "height": 120, "fx": 142.6, "fy": 142.6, "cx": 79.5, "cy": 59.5, "depthScale": 0.001})";
  for (int i = 0; i < 2; ++i) {
    const std::string dir = root + "/00000" + std::to_string(i);
    mkdir(dir.c_str(), 0755);
    cv::imwrite(dir + "/color.png", cv::Mat(120, 160, CV_8UC3, cv::Scalar(10, 20, 100 + i)));
    cv::imwrite(dir + "/depth.png", cv::Mat(120, 160, CV_16UC1, cv::Scalar(900 + i)));
  }
  return root;
}

TEST(CameraCaptureService, ReplaysARecordedFolderOnTheCameraIdsTopicsWithMatchingStamps) {
  TestSystem system("camera_capture_replay");
  const std::string recording = write_recording(system);
  system.start_service("camera_capture", "camera_capture", "camera_capture.textproto",
                       "camera_id: \"cam1\" source: \"replay\" replay { path: \"" + recording + "\" rate_hz: 20 }");
  std::mutex mutex;
  std::set<StampNs> color_stamps, cloud_stamps;
  std::string cloud_frame;
  auto color_sub = system.node().subscribe<sensor_msgs::msg::Image>(
      "rt/cam1/color/image_raw", qos::kSensorLarge,
      [&](const sensor_msgs::msg::Image& m) { color_stamps.insert(msgs::to_stamp(m.header().stamp())); });
  auto cloud_sub = system.node().subscribe<sensor_msgs::msg::PointCloud2>(
      "rt/cam1/points", qos::kSensorLarge, [&](const sensor_msgs::msg::PointCloud2& m) {
        cloud_stamps.insert(msgs::to_stamp(m.header().stamp()));
        cloud_frame = m.header().frame_id();
      });
  const auto common = [&] {
    size_t n = 0;
    for (StampNs s : cloud_stamps) n += color_stamps.count(s);
    return n;
  };
  ASSERT_TRUE(system.wait_for([&] { return common() >= 3; }, 30s)) << system.logs();
  EXPECT_EQ(cloud_frame, "cam1_color_optical_frame");
}

TEST(CameraCaptureService, AMissingOpenNI2DeviceIsAClearStartUpErrorAndANonZeroExit) {
  TestSystem system("camera_capture_openni2");
  // Under tools/sanitize.sh: OpenNI2's driver plug-ins leak what their static constructors
  // allocate, and LeakSanitizer can tell it is theirs (tools/sanitize/lsan.supp) only with the
  // slow unwinder, which reaches libOpenNI2's frames through the plug-ins' (no frame pointers).
  // The child inherits this environment; this process already parsed its own options.
  if (std::getenv("PROXFUSION_SANITIZED")) {
    const char* asan = std::getenv("ASAN_OPTIONS");
    setenv("ASAN_OPTIONS", (std::string(asan ? asan : "") + ":fast_unwind_on_malloc=0").c_str(), 1);
  }
  auto& process = system.start_service("camera_capture", "camera_capture", "camera_capture.textproto",
                                       "source: \"openni2\" openni2 { device_uri: \"no-such-device\" }");
  ASSERT_TRUE(process.wait_for_exit(30s));
  EXPECT_EQ(process.exit_code(), 4);
  const std::string log = read_log(system, "camera_capture");
  EXPECT_NE(log.find("cannot start"), std::string::npos) << log;
  EXPECT_NE(log.find("OpenNI2"), std::string::npos) << log;
}

TEST(CameraCaptureService, AnUnknownSourceIsAConfigErrorNamingTheField) {
  TestSystem system("camera_capture_bad_source");
  auto& process =
      system.start_service("camera_capture", "camera_capture", "camera_capture.textproto", "source: \"usb\"");
  ASSERT_TRUE(process.wait_for_exit(30s));
  EXPECT_EQ(process.exit_code(), 2);
  const std::string log = read_log(system, "camera_capture");
  EXPECT_NE(log.find("'source'"), std::string::npos) << log;
}

}  // namespace
}  // namespace proxfusion
