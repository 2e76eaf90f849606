// Benchmarks of perception on 640x480 clouds (Google Benchmark; quote the medians):
//   BM_Segment/synthetic     plane + clusters, synthetic table scene (5 cubes + mug, 1 m, 40 deg)
//   BM_Segment/real          plane + clusters, PCL's real tabletop capture
//   BM_RecognizeObject/...   recognition of one segmented object against the whole library (a synthetic
//                            cube and mug, the real scene's milk carton)
//   BM_Frame                 one whole frame (segmentation + recognition of every object + tracking + handle)
//   BM_Stream30Hz/F/B        the adapter fed F clouds at 30 Hz (wall clock) from another thread on the
//                            in-process transport, recognising at most B objects per frame (0: all):
//                            frames processed, dropped (a newer one arrived first) and latency
//   BM_TouchRecognize/...    touch recognition of a synthetic finger cloud of N points of the shaker,
//                            can or mug against those three: with a TouchRecognizer made once
//                            (prepared) or recognize_from_touch (one_shot: preparing the three too)
//   BM_TouchPrepare          a TouchRecognizer for the whole library
// Run: build/bin/perception_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "perception.pb.h"
#include "proxfusion/perception/adapter.h"
#include "proxfusion/perception/model_library.h"
#include "proxfusion/perception/pcd_io.h"
#include "proxfusion/perception/pipeline.h"
#include "proxfusion/perception/touch_recognition.h"
#include "proxfusion/transport/fake_node.h"
#include "proxfusion/transport/qos.h"
#include "support/cloud_msg.h"
#include "support/finger_cloud.h"
#include "support/synthetic_scene.h"

namespace proxfusion::perception {
namespace {

std::shared_ptr<const ModelLibrary> library() {
  static const auto lib = std::make_shared<const ModelLibrary>(load_library(PERCEPTION_MODELS_FILE));
  return lib;
}

const mesh::TriangleMesh& mug_mesh() {
  static const mesh::TriangleMesh mesh =
      mesh::load_obj(std::string(PROXFUSION_SHARED_DATA_DIR) + "/ycb/025_mug/mug_visual.obj");
  return mesh;
}

struct SyntheticFrame {
  testing::SyntheticScene scene;
  testing::RenderedScene rendered;
};

// The benchmark scene: five 2.5 cm cubes and the YCB mug, camera 1 m away, 40 deg down.
const SyntheticFrame& synthetic_frame() {
  static const SyntheticFrame frame = [] {
    SyntheticFrame f;
    const Vector3 target(0.6, 0.0, 0.0);
    f.scene.X_WorldCamera = testing::camera_looking_at(target, 1.0, 40.0, 0.0);
    f.scene.table_center = Eigen::Vector2d(0.6, 0.0);
    const double cubes[5][3] = {
        {0.55, 0.12, 0.3}, {0.68, 0.10, 1.1}, {0.50, -0.10, -0.4}, {0.70, -0.12, 0.8}, {0.62, 0.0, 0.0}};
    for (const auto& c : cubes) {
      testing::SceneObject cube;
      cube.box_size = Vector3::Constant(0.025);
      cube.X_WorldObject = make_pose_rpy(Vector3(c[0], c[1], 0), 0, 0, c[2]);
      f.scene.objects.push_back(cube);
    }
    testing::SceneObject mug;
    mug.mesh = &mug_mesh();
    mug.X_WorldObject = make_pose_rpy(Vector3(0.45, 0.02, 0), 0, 0, 0.6);
    f.scene.objects.push_back(mug);
    f.rendered = testing::render(f.scene);
    return f;
  }();
  return frame;
}

const Cloud& real_scene() {
  static const Cloud cloud =
      load_pcd(std::string(PROXFUSION_SHARED_DATA_DIR) + "/pcl/milk_cartoon_all_small_clorox.pcd");
  return cloud;
}

void BM_Segment(benchmark::State& state, const Cloud& (*cloud)()) {
  const PipelineParams params;
  const Cloud& c = cloud();
  size_t clusters = 0, object_points = 0;
  double plane_ms = 0, points_ms = 0, cluster_ms = 0;
  for (auto _ : state) {
    const SegmentationResult result = segment(c, params.segmentation);
    clusters = result.clusters.size();
    object_points = result.object_points;
    plane_ms += result.plane_ms;
    points_ms += result.points_ms;
    cluster_ms += result.cluster_ms;
    benchmark::DoNotOptimize(result);
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["clusters"] = static_cast<double>(clusters);
  state.counters["object_points"] = static_cast<double>(object_points);
  state.counters["plane_ms"] = plane_ms / n;
  state.counters["points_ms"] = points_ms / n;
  state.counters["cluster_ms"] = cluster_ms / n;
  state.counters["points"] = static_cast<double>(c.size());
}
const Cloud& synthetic_cloud() { return synthetic_frame().rendered.cloud; }
BENCHMARK_CAPTURE(BM_Segment, synthetic, &synthetic_cloud)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Segment, real, &real_scene)->Unit(benchmark::kMillisecond);

// Object `which` of the synthetic frame (0-4 cubes, 5 the mug), as segmentation cuts it out.
Points synthetic_object(int which) {
  const SyntheticFrame& f = synthetic_frame();
  const SegmentationResult result = segment(f.rendered.cloud, PipelineParams{}.segmentation);
  for (const auto& cluster : result.clusters) {
    int votes = 0;
    for (int i : cluster) votes += f.rendered.object_of_pixel[static_cast<size_t>(i)] == which ? 1 : 0;
    if (votes * 2 > static_cast<int>(cluster.size())) return gather(f.rendered.cloud, cluster);
  }
  return {};
}

// The milk carton of PCL's real scene (13 600 points), as segmentation cuts it out.
Points real_carton() {
  const SegmentationResult result = segment(real_scene(), PipelineParams{}.segmentation);
  for (const auto& cluster : result.clusters) {
    const Points points = gather(real_scene(), cluster);
    if ((point_stats(points).centroid - Vector3(-0.056, -0.137, 0.774)).norm() < 0.03) return points;
  }
  return {};
}

void BM_RecognizeObject(benchmark::State& state, int which) {
  const Points object = which >= 0 ? synthetic_object(which) : real_carton();
  Recognizer recognizer(library(), PipelineParams{}.recognition);
  std::string label = "none";
  RecognitionStats total;
  for (auto _ : state) {
    RecognitionStats stats;
    const auto instances = recognizer.recognize_object(object, Eigen::Vector3f::Zero(), &stats);
    if (!instances.empty()) label = instances.front().label;
    benchmark::DoNotOptimize(instances);
    total.features_ms += stats.features_ms;
    total.match_ms += stats.match_ms;
    total.group_ms += stats.group_ms;
    total.refine_ms += stats.refine_ms;
    total.verify_ms += stats.verify_ms;
    total.scene_keypoints = stats.scene_keypoints;
    total.hypotheses = stats.hypotheses;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["points"] = static_cast<double>(object.size());
  state.counters["keypoints"] = total.scene_keypoints;
  state.counters["hypotheses"] = total.hypotheses;
  state.counters["features_ms"] = total.features_ms / n;
  state.counters["match_ms"] = total.match_ms / n;
  state.counters["group_ms"] = total.group_ms / n;
  state.counters["refine_ms"] = total.refine_ms / n;
  state.counters["verify_ms"] = total.verify_ms / n;
  state.SetLabel(label);
}
BENCHMARK_CAPTURE(BM_RecognizeObject, cube, 0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RecognizeObject, mug, 5)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RecognizeObject, real_carton, -1)->Unit(benchmark::kMillisecond);

void BM_Frame(benchmark::State& state) {
  const SyntheticFrame& f = synthetic_frame();
  Pipeline pipeline(testing::every_object_params(), library());
  StampNs stamp = 0;
  for (auto _ : state) {
    stamp += kNsPerSecond / 30;
    const FrameResult result = pipeline.process(f.rendered.cloud, stamp, f.scene.X_WorldCamera);
    benchmark::DoNotOptimize(result);
  }
}
BENCHMARK(BM_Frame)->Unit(benchmark::kMillisecond);

void BM_Stream30Hz(benchmark::State& state) {
  const int frames = static_cast<int>(state.range(0));
  const SyntheticFrame& f = synthetic_frame();
  pb::PerceptionConfig config;
  config.set_camera_input(pb::PerceptionConfig::POINTS);  // fed PointCloud2
  config.mutable_recognition()->set_max_per_frame(static_cast<uint32_t>(state.range(1)));
  const StampNs period = kNsPerSecond / 30;
  double processed = 0, dropped = 0, latency_median = 0, latency_max = 0, labelled = 0;
  for (auto _ : state) {
    FakeBus bus;
    Executor executor;
    Diagnostics service_diagnostics, feeder_diagnostics;
    FakeNode service_node(bus, executor, service_diagnostics), feeder(bus, executor, feeder_diagnostics);
    PerceptionAdapter adapter(service_node, config, library());
    auto raw = feeder.advertise<geometry_msgs::msg::TransformStamped>("rt/artag/extrinsics", qos::kLatched);
    raw.publish(msgs::to_transform_stamped(f.scene.X_WorldCamera, 0, "base", "camera_color_optical_frame"));
    // Latency: from the moment a cloud is handed to the transport to its objects' arrival.
    std::mutex mutex;
    std::vector<std::chrono::steady_clock::time_point> sent(static_cast<size_t>(frames));
    std::vector<double> latencies;
    size_t last_objects = 0, last_labelled = 0;
    auto objects = feeder.subscribe<proxfusion_msgs::msg::DetectedObjectArray>(
        "rt/perception/objects", qos::kState, [&](const proxfusion_msgs::msg::DetectedObjectArray& m) {
          const auto index = static_cast<size_t>(msgs::to_stamp(m.header().stamp()) / period);
          std::lock_guard<std::mutex> lock(mutex);
          latencies.push_back(
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - sent[index]).count());
          last_objects = m.objects().size();
          last_labelled = static_cast<size_t>(std::count_if(m.objects().begin(), m.objects().end(),
                                                            [](const auto& o) { return o.label() != "unknown"; }));
        });
    auto cloud_pub = feeder.advertise<sensor_msgs::msg::PointCloud2>("rt/camera/points", qos::kSensorLarge);
    std::vector<sensor_msgs::msg::PointCloud2> clouds;
    for (int i = 0; i < frames; ++i) clouds.push_back(testing::to_point_cloud2(f.rendered.cloud, i * period));
    executor.spin_until([] { return false; }, std::chrono::milliseconds(50));  // extrinsics in
    std::atomic<bool> done{false};
    std::thread camera([&] {
      auto next = std::chrono::steady_clock::now();
      for (int i = 0; i < frames; ++i) {
        std::this_thread::sleep_until(next);
        {
          std::lock_guard<std::mutex> lock(mutex);
          sent[static_cast<size_t>(i)] = std::chrono::steady_clock::now();
        }
        cloud_pub.publish(clouds[static_cast<size_t>(i)]);
        next += std::chrono::nanoseconds(period);
      }
      done = true;
    });
    executor.spin_until(
        [&] {
          return done &&
                 service_diagnostics.value("frames/processed") +
                         service_diagnostics.value("dropped/rt/camera/points") >=
                     static_cast<uint64_t>(frames) &&
                 latencies.size() >= service_diagnostics.value("frames/processed");
        },
        std::chrono::seconds(120));
    camera.join();
    processed = static_cast<double>(service_diagnostics.value("frames/processed"));
    dropped = static_cast<double>(service_diagnostics.value("dropped/rt/camera/points"));
    std::sort(latencies.begin(), latencies.end());
    latency_median = latencies.empty() ? 0 : latencies[latencies.size() / 2];
    latency_max = latencies.empty() ? 0 : latencies.back();
    labelled = static_cast<double>(last_labelled) / std::max<size_t>(1, last_objects);
  }
  state.counters["sent"] = frames;
  state.counters["processed"] = processed;
  state.counters["dropped"] = dropped;
  state.counters["latency_median_ms"] = latency_median;
  state.counters["latency_max_ms"] = latency_max;
  state.counters["labelled_last_frame"] = labelled;
}
BENCHMARK(BM_Stream30Hz)->Args({150, 2})->Args({150, 0})->Iterations(1)->Unit(benchmark::kMillisecond);

const std::vector<std::string> kTouchCandidates = {"salt_shaker", "005_tomato_soup_can", "025_mug"};

// Finger clouds of candidate `which` (kTouchCandidates order), `count` points each, seeded.
std::vector<testing::FingerCloud> finger_clouds(int which, int count) {
  static const auto shaker = std::make_shared<const mesh::TriangleMesh>(mesh::make_cylinder(0.02, 0.08, 32));
  static const auto can = std::make_shared<const mesh::TriangleMesh>(
      mesh::load_obj(std::string(PROXFUSION_SHARED_DATA_DIR) + "/ycb/005_tomato_soup_can/tomato_soup_can_visual.obj"));
  static const auto mug = std::make_shared<const mesh::TriangleMesh>(mug_mesh());
  const mesh::MeshBvh shape(which == 0 ? shaker : which == 1 ? can : mug);
  std::mt19937_64 rng(static_cast<uint64_t>(100 + which));
  testing::FingerCloudShape how;
  how.count = count;
  std::vector<testing::FingerCloud> clouds;
  for (int i = 0; i < 16; ++i) clouds.push_back(testing::finger_cloud(shape, how, rng));
  return clouds;
}

void BM_TouchRecognize(benchmark::State& state, bool prepared) {
  const int which = static_cast<int>(state.range(0));
  const std::vector<testing::FingerCloud> clouds = finger_clouds(which, static_cast<int>(state.range(1)));
  const auto recognizer = prepared ? std::make_unique<const TouchRecognizer>(library()) : nullptr;
  size_t i = 0;
  int right = 0, total = 0;
  for (auto _ : state) {
    const testing::FingerCloud& cloud = clouds[i++ % clouds.size()];
    const std::vector<TouchMatch> matches =
        recognizer ? recognizer->recognize(kTouchCandidates, cloud.points, cloud.support_z)
                   : recognize_from_touch(*library(), kTouchCandidates, cloud.points, cloud.support_z);
    right += matches.front().label == kTouchCandidates[static_cast<size_t>(which)] ? 1 : 0;
    ++total;
    benchmark::DoNotOptimize(matches);
  }
  state.counters["right"] = static_cast<double>(right) / std::max(1, total);
  state.SetLabel(kTouchCandidates[static_cast<size_t>(which)]);
}
BENCHMARK_CAPTURE(BM_TouchRecognize, prepared, true)
    ->ArgsProduct({{0, 1, 2}, {40, 150, 300}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_TouchRecognize, one_shot, false)->ArgsProduct({{0, 1, 2}, {150}})->Unit(benchmark::kMillisecond);

void BM_TouchPrepare(benchmark::State& state) {
  for (auto _ : state) {
    const TouchRecognizer recognizer(library());
    benchmark::DoNotOptimize(&recognizer);
  }
  state.counters["models"] = static_cast<double>(library()->models.size());
}
BENCHMARK(BM_TouchPrepare)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace proxfusion::perception

BENCHMARK_MAIN();
