// Frame -> PointCloud2: the organized XYZRGB cloud of one 640x480 RGB-D frame, as camera_capture
// publishes it (target <= 5 ms median).
//   build/bin/camera_capture_bench --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <random>

#include "proxfusion/camera_capture/camera_capture_adapter.h"
#include "proxfusion/camera_capture/point_cloud.h"
#include "proxfusion/msgs/convert.h"

namespace {

using namespace proxfusion::camera_capture;

RgbdImage make_frame(const Intrinsics& k) {
  RgbdImage images;
  images.color.create(static_cast<int>(k.height), static_cast<int>(k.width), CV_8UC3);
  images.depth.create(static_cast<int>(k.height), static_cast<int>(k.width), CV_16UC1);
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> byte(0, 255), depth(600, 1400), hole(0, 19);
  for (int v = 0; v < images.depth.rows; ++v) {
    for (int u = 0; u < images.depth.cols; ++u) {
      images.color.at<cv::Vec3b>(v, u) = cv::Vec3b(byte(rng), byte(rng), byte(rng));
      images.depth.at<uint16_t>(v, u) = hole(rng) == 0 ? 0 : static_cast<uint16_t>(depth(rng));  // 5 % no return
    }
  }
  return images;
}

// The whole conversion: message allocation, fields, back-projection, colour packing.
void BM_FrameToPointCloud2(benchmark::State& state) {
  const Intrinsics k;  // 640x480, fx = fy = 570.3
  const RgbdImage images = make_frame(k);
  const auto header = proxfusion::msgs::make_header(1, "camera_color_optical_frame");
  for (auto _ : state) {
    auto cloud = to_point_cloud(images, k, header);
    benchmark::DoNotOptimize(cloud.data().data());
  }
  state.SetItemsProcessed(state.iterations() * 640 * 480);
}
BENCHMARK(BM_FrameToPointCloud2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The back-projection alone, into a buffer that is reused.
void BM_DepthToXyzrgb(benchmark::State& state) {
  const Intrinsics k;
  const RgbdImage images = make_frame(k);
  std::vector<uint8_t> buffer(640 * 480 * kPointStep);
  for (auto _ : state) {
    benchmark::DoNotOptimize(depth_to_xyzrgb(images, k, buffer.data()));
  }
}
BENCHMARK(BM_DepthToXyzrgb)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
