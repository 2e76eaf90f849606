// Benchmarks of perception on 640x480 clouds (Google Benchmark; quote the medians):
//   BM_Segment/synthetic     plane + clusters, synthetic table scene (5 cubes + mug, 1 m, 40 deg)
//   BM_Segment/real          plane + clusters, PCL's real tabletop capture
//   BM_RecognizeObject/...   recognition of one segmented object against the whole library
//   BM_Frame/synthetic       one whole frame (segmentation + recognition + tracking + handle)
// Run: build/bin/perception_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "proxfusion/perception/model_library.h"
#include "proxfusion/perception/pcd_io.h"
#include "proxfusion/perception/pipeline.h"
#include "support/synthetic_scene.h"

namespace proxfusion::perception {
namespace {

std::shared_ptr<const ModelLibrary> library() {
  static const auto lib = std::make_shared<const ModelLibrary>(load_library(PERCEPTION_MODELS_FILE));
  return lib;
}

const TriangleMesh& mug_mesh() {
  static const TriangleMesh mesh = load_obj(std::string(PROXFUSION_SHARED_DATA_DIR) + "/ycb/025_mug/mug_visual.obj");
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
    const double cubes[5][3] = {{0.55, 0.12, 0.3}, {0.68, 0.10, 1.1}, {0.50, -0.10, -0.4}, {0.70, -0.12, 0.8}, {0.62, 0.0, 0.0}};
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
  static const Cloud cloud = load_pcd(std::string(PROXFUSION_SHARED_DATA_DIR) + "/pcl/milk_cartoon_all_small_clorox.pcd");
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

void BM_RecognizeObject(benchmark::State& state, int which) {
  const Points object = synthetic_object(which);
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

void BM_Frame(benchmark::State& state) {
  const SyntheticFrame& f = synthetic_frame();
  Pipeline pipeline(PipelineParams{}, library());
  StampNs stamp = 0;
  for (auto _ : state) {
    stamp += kNsPerSecond / 30;
    const FrameResult result = pipeline.process(f.rendered.cloud, stamp, f.scene.X_WorldCamera);
    benchmark::DoNotOptimize(result);
  }
}
BENCHMARK(BM_Frame)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace proxfusion::perception

BENCHMARK_MAIN();
