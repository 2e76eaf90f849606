#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <fstream>
#include <iterator>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "proxfusion/camera_capture/replay.h"
#include "proxfusion/camera_capture/replay_source.h"

namespace proxfusion::camera_capture {
namespace {

const char* kCameraInfo =
    R"({"width": 64, "height": 48, "fx": 50.5, "fy": 51.5, "cx": 31.5, "cy": 23.5, "depthScale": 0.001,)"
    R"( "frameId": "camera_color_optical_frame"})";

class TempFolder {
 public:
  TempFolder() {
    char pattern[] = "/tmp/camera_capture_replay_XXXXXX";
    path_ = mkdtemp(pattern);
  }
  ~TempFolder() { std::system(("rm -rf '" + path_ + "'").c_str()); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

void write_text(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// A frame as `proxfusion sim-render` writes it; the colour encodes `tag` in its red channel.
void write_frame(const std::string& folder, uint8_t tag, bool with_info = true) {
  mkdir(folder.c_str(), 0755);
  cv::Mat bgr(48, 64, CV_8UC3, cv::Scalar(30, 20, tag));  // B G R on disk
  cv::Mat depth(48, 64, CV_16UC1, cv::Scalar(750));
  depth.at<uint16_t>(5, 6) = 0;
  ASSERT_TRUE(cv::imwrite(folder + "/color.png", bgr));
  ASSERT_TRUE(cv::imwrite(folder + "/depth.png", depth));
  if (with_info) write_text(folder + "/camera_info.json", kCameraInfo);
}

TEST(ReadCameraInfoJson, ReadsTheSimRenderJson) {
  TempFolder dir;
  write_text(dir.path() + "/camera_info.json", kCameraInfo);
  const Intrinsics k = read_camera_info_json(dir.path() + "/camera_info.json");
  EXPECT_EQ(k.width, 64u);
  EXPECT_EQ(k.height, 48u);
  EXPECT_DOUBLE_EQ(k.fx, 50.5);
  EXPECT_DOUBLE_EQ(k.fy, 51.5);
  EXPECT_DOUBLE_EQ(k.cx, 31.5);
  EXPECT_DOUBLE_EQ(k.depth_scale, 0.001);
}

TEST(ReadCameraInfoJson, RejectsZeroFocalLengthAndBrokenJsonNamingTheFile) {
  TempFolder dir;
  const std::string path = dir.path() + "/camera_info.json";
  write_text(path, R"({"width": 64, "height": 48, "fx": 0, "fy": 50})");
  try {
    read_camera_info_json(path);
    FAIL() << "accepted fx = 0";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(path), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("focal"), std::string::npos) << error.what();
  }
  write_text(path, "{\"width\": ");
  EXPECT_THROW(read_camera_info_json(path), std::runtime_error);
  EXPECT_THROW(read_camera_info_json(dir.path() + "/missing.json"), std::runtime_error);
}

TEST(ReplayFolder, ASimRenderFolderIsOneFrameInRgbOrder) {
  TempFolder dir;
  write_frame(dir.path(), 200);
  ReplayFolder folder(dir.path());
  ASSERT_EQ(folder.size(), 1u);
  const SourceFrame frame = folder.load(0);
  ASSERT_TRUE(frame.has_images());
  EXPECT_EQ(frame.images.color.at<cv::Vec3b>(0, 0), cv::Vec3b(200, 20, 30));  // R G B
  EXPECT_EQ(frame.images.depth.at<uint16_t>(0, 0), 750);
  EXPECT_EQ(frame.images.depth.at<uint16_t>(5, 6), 0);
  EXPECT_DOUBLE_EQ(frame.intrinsics.fx, 50.5);
}

TEST(ReplayFolder, SubfoldersAreFramesInNameOrderAndMayShareTheFolderCameraInfo) {
  TempFolder dir;
  write_text(dir.path() + "/camera_info.json", kCameraInfo);
  write_frame(dir.path() + "/000002", 3, false);
  write_frame(dir.path() + "/000000", 1, false);
  write_frame(dir.path() + "/000001", 2);
  mkdir((dir.path() + "/notes").c_str(), 0755);  // no color.png: ignored
  ReplayFolder folder(dir.path());
  ASSERT_EQ(folder.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(folder.load(i).images.color.at<cv::Vec3b>(0, 0)[0], i + 1) << i;
  }
}

TEST(ReplayFolder, PcdFilesArePointsOnlyFramesAndStayOrganized) {
  const std::string scene = std::string(PROXFUSION_SHARED_DATA_DIR) + "/pcl/milk_cartoon_all_small_clorox.pcd";
  const PackedCloud cloud = read_pcd_xyzrgb(scene);
  EXPECT_EQ(cloud.width, 640u);
  EXPECT_EQ(cloud.height, 480u);
  ASSERT_EQ(cloud.data.size(), 640u * 480u * kPointStep);
  size_t finite = 0, coloured = 0;
  for (size_t i = 0; i < 640u * 480u; ++i) {
    float p[4];
    std::memcpy(p, cloud.data.data() + i * kPointStep, sizeof p);
    uint32_t rgb;
    std::memcpy(&rgb, &p[3], sizeof rgb);
    if (std::isfinite(p[2])) ++finite;
    if (rgb != 0) ++coloured;
    EXPECT_EQ(rgb >> 24, 0u);  // alpha stripped: 0x00RRGGBB
  }
  EXPECT_GT(finite, 100000u);
  EXPECT_GT(coloured, 100000u);

  TempFolder dir;
  std::ifstream src(scene, std::ios::binary);
  std::ofstream(dir.path() + "/scene.pcd", std::ios::binary) << src.rdbuf();
  ReplayFolder folder(dir.path());
  ASSERT_EQ(folder.size(), 1u);
  const SourceFrame frame = folder.load(0);
  EXPECT_FALSE(frame.has_images());
  EXPECT_EQ(frame.points.width, 640u);
}

TEST(ReplayFolder, AnEmptyOrTruncatedPcdFileIsAnErrorNamingIt) {
  TempFolder dir;
  const std::string empty = dir.path() + "/empty.pcd", truncated = dir.path() + "/truncated.pcd";
  std::ofstream(empty, std::ios::binary).flush();
  std::ifstream src(std::string(PROXFUSION_SHARED_DATA_DIR) + "/pcl/milk_cartoon_all_small_clorox.pcd",
                    std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(src)), std::istreambuf_iterator<char>());
  std::ofstream(truncated, std::ios::binary) << bytes.substr(0, 5000);
  for (const std::string& path : {empty, truncated}) {
    try {
      read_pcd_xyzrgb(path);
      ADD_FAILURE() << path << " was read";
    } catch (const std::runtime_error& error) {
      EXPECT_NE(std::string(error.what()).find(path), std::string::npos) << error.what();
    }
  }
}

TEST(ReplayFolder, AFolderWithoutFramesOrWithInconsistentFilesIsAnError) {
  TempFolder dir;
  EXPECT_THROW(ReplayFolder(dir.path()), std::runtime_error);
  EXPECT_THROW(ReplayFolder(dir.path() + "/absent"), std::runtime_error);
  // Depth of another size than camera_info says.
  write_frame(dir.path(), 1);
  cv::Mat small(10, 10, CV_16UC1, cv::Scalar(1));
  cv::imwrite(dir.path() + "/depth.png", small);
  ReplayFolder folder(dir.path());
  EXPECT_THROW(folder.load(0), std::runtime_error);
  // 8-bit depth is not millimetres.
  cv::imwrite(dir.path() + "/depth.png", cv::Mat(48, 64, CV_8UC1, cv::Scalar(1)));
  EXPECT_THROW(folder.load(0), std::runtime_error);
  EXPECT_THROW(ReplaySource(ReplaySettings{dir.path(), 30.0, true}), std::runtime_error);
}

std::string error_of_load(const ReplayFolder& folder) {
  try {
    folder.load(0);
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  return {};
}

// Regression (found while writing the fuzz target replay, which reports it as out-of-memory): a
// 100-byte color.png whose header says 30000 x 30000 made OpenCV allocate 2.7 GB before it found
// the data missing. The header is read first now and must give camera_info's size; a file that is
// not a PNG is refused.
TEST(ReplayFolder, AnImageWhoseHeaderClaimsAnotherSizeIsRefusedBeforeItIsDecoded) {
  TempFolder dir;
  write_frame(dir.path(), 1);
  std::vector<uchar> png;
  ASSERT_TRUE(cv::imencode(".png", cv::Mat(48, 64, CV_8UC3, cv::Scalar(1, 2, 3)), png));
  ASSERT_GT(png.size(), 24u);
  // IHDR width and height (big-endian at bytes 16 and 20) say 30000 x 30000; the CRC is not
  // even looked at.
  for (size_t at : {size_t{16}, size_t{20}}) {
    const uchar thirty_thousand[4] = {0, 0, 0x75, 0x30};
    std::copy(thirty_thousand, thirty_thousand + 4, png.begin() + static_cast<std::ptrdiff_t>(at));
  }
  std::ofstream(dir.path() + "/color.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  const ReplayFolder folder(dir.path());
  std::string error = error_of_load(folder);
  EXPECT_NE(error.find("color.png: is 30000x30000, camera_info.json says 64x48"), std::string::npos) << error;

  // A JPEG (which cv::imread would have read) under the name color.png.
  std::vector<uchar> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", cv::Mat(48, 64, CV_8UC3, cv::Scalar(1, 2, 3)), jpeg));
  std::ofstream(dir.path() + "/color.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(jpeg.data()), static_cast<std::streamsize>(jpeg.size()));
  error = error_of_load(folder);
  EXPECT_NE(error.find("color.png: not a PNG file"), std::string::npos) << error;
  write_frame(dir.path(), 1);
  write_text(dir.path() + "/depth.png", "");
  error = error_of_load(folder);
  EXPECT_NE(error.find("depth.png: not a PNG file"), std::string::npos) << error;
}

TEST(ReplaySource, DeliversFramesInOrderAtItsRateAndStopsAtTheEndWithoutLoop) {
  TempFolder dir;
  write_text(dir.path() + "/camera_info.json", kCameraInfo);
  for (int i = 0; i < 3; ++i)
    write_frame(dir.path() + "/00000" + std::to_string(i), static_cast<uint8_t>(10 + i), false);
  ReplaySource source(ReplaySettings{dir.path(), 50.0, false});
  std::mutex mutex;
  std::condition_variable done;
  std::vector<int> reds;
  std::vector<StampNs> stamps;
  FrameSource::Callbacks callbacks;
  callbacks.on_frame = [&](SourceFrame&& frame) {
    std::lock_guard<std::mutex> lock(mutex);
    reds.push_back(frame.images.color.at<cv::Vec3b>(0, 0)[0]);
    stamps.push_back(frame.stamp);
    done.notify_all();
  };
  source.start(callbacks);
  {
    std::unique_lock<std::mutex> lock(mutex);
    ASSERT_TRUE(done.wait_for(lock, std::chrono::seconds(5), [&] { return reds.size() == 3; }));
  }
  source.stop();
  EXPECT_EQ(reds, (std::vector<int>{10, 11, 12}));
  // 50 Hz: about 20 ms apart (generous bounds: a loaded 2-core machine).
  EXPECT_GT(stamps[2] - stamps[0], 30'000'000);
  EXPECT_NE(source.describe().find("3 frames"), std::string::npos);
}

}  // namespace
}  // namespace proxfusion::camera_capture
