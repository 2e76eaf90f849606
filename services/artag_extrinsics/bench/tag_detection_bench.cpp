// Tag detection on a 640x480 frame (target <= 10 ms median), with the service's detector settings
// (tag36h11, quad_decimate 1.5, refine_edges, one thread) on a synthesized frame: the 6 cm wrist tag
// at ~1 m on a textured background; and the whole per-image work of the service.
//   build/bin/artag_extrinsics_bench --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "proxfusion/artag_extrinsics/testing/cases.h"

namespace {

using namespace proxfusion;
using namespace proxfusion::artag_extrinsics;

// A frame like the simulator's: a cluttered background (random blocks and gradients, so the
// quad detector has edges to reject), the tag ~1 m away, blur and noise.
cv::Mat frame(uint32_t seed) {
  cv::Mat rgb(480, 640, CV_8UC3);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> coord_x(0, 639), coord_y(0, 479), size(10, 120), level(30, 230);
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) rgb.at<cv::Vec3b>(y, x) = cv::Vec3b(80 + x / 8, 90 + y / 8, 100);
  }
  for (int i = 0; i < 60; ++i) {
    const cv::Point p(coord_x(rng), coord_y(rng));
    cv::rectangle(rgb, cv::Rect(p, cv::Size(size(rng), size(rng))), cv::Scalar(level(rng), level(rng), level(rng)),
                  cv::FILLED);
  }
  testing::RenderOptions options;
  options.seed = seed;
  Isometry3 X = Isometry3::Identity();
  X.linear() =
      (Eigen::AngleAxisd(M_PI, Vector3::UnitX()) * Eigen::AngleAxisd(0.4, Vector3::UnitY())).toRotationMatrix();
  X.translation() = Vector3(0.05, -0.03, 1.0);
  testing::draw_tag(rgb, testing::TagTarget{}, X, PinholeCamera{}, options);
  testing::apply_sensor_effects(rgb, options);
  return rgb;
}

cv::Mat gray_of(const cv::Mat& rgb) {
  cv::Mat gray;
  cv::cvtColor(rgb, gray, cv::COLOR_RGB2GRAY);
  return gray;
}

void detect(benchmark::State& state, const DetectorSettings& settings) {
  const cv::Mat gray = gray_of(frame(1));
  TagDetector detector(settings);
  if (detector.detect(gray).size() != 1) state.SkipWithError("the synthesized tag was not detected");
  for (auto _ : state) benchmark::DoNotOptimize(detector.detect(gray));
}

// The service's settings (shipped config: quad_decimate 1.5, refine_edges).
void BM_DetectTag640x480(benchmark::State& state) { detect(state, DetectorSettings{}); }
BENCHMARK(BM_DetectTag640x480)->Unit(benchmark::kMillisecond)->UseRealTime();

// Argument: quad_decimate x 10 (10 = full resolution).
void BM_DetectTag640x480_QuadDecimate(benchmark::State& state) {
  DetectorSettings settings;
  settings.quad_decimate = static_cast<double>(state.range(0)) / 10.0;
  detect(state, settings);
}
BENCHMARK(BM_DetectTag640x480_QuadDecimate)->Arg(10)->Arg(15)->Arg(20)->Unit(benchmark::kMillisecond)->UseRealTime();

// Detection and pose of every tag, as ExtrinsicsEstimator::process_image does per image (with
// the RGB -> grey conversion of the adapter).
void BM_ProcessImage640x480(benchmark::State& state) {
  const cv::Mat rgb = frame(2);
  Diagnostics diagnostics;
  EstimatorSettings settings;
  ExtrinsicsEstimator estimator(settings, diagnostics);
  StampNs stamp = 0;
  for (auto _ : state) {
    const auto detections = estimator.process_image(stamp += 33'000'000, gray_of(rgb), PinholeCamera{});
    benchmark::DoNotOptimize(detections.data());
  }
  if (diagnostics.value("tags/none_in_view") > 0) state.SkipWithError("tag not found");
}
BENCHMARK(BM_ProcessImage640x480)->Unit(benchmark::kMillisecond)->UseRealTime();

// A real photo (799x533, 10 tags, a busy scene) of libapriltag's test data, for scale.
void BM_DetectRealPhoto799x533(benchmark::State& state) {
  const cv::Mat gray = cv::imread(std::string(PROXFUSION_SHARED_DATA_DIR) + "/apriltag/34139872896_defdb2f8d9_c.jpg",
                                  cv::IMREAD_GRAYSCALE);
  if (gray.empty()) {
    state.SkipWithError("shared data missing");
    return;
  }
  TagDetector detector(DetectorSettings{});
  for (auto _ : state) benchmark::DoNotOptimize(detector.detect(gray));
}
BENCHMARK(BM_DetectRealPhoto799x533)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
