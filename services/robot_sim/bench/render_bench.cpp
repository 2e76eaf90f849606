// Render time of one 640x480 depth + colour frame (ideal render, then the depth/colour noise),
// the simulator's most expensive step. Target: median <= 10 ms on one core.
//   build/bin/robot_sim_render_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "proxfusion/robot_sim/simulation.h"

namespace {

proxfusion::sim::Simulation make(const std::string& scene) {
  proxfusion::sim::MeshCache meshes;
  return proxfusion::sim::Simulation(
      proxfusion::sim::build_world(proxfusion::sim::load_scene_file(std::string(PROXFUSION_SOURCE_DIR) +
                                                                    "/deploy/scenes/" + scene + ".textproto"),
                                   1, meshes),
      0);
}

void BM_RenderFrame(benchmark::State& state, const std::string& scene) {
  auto sim = make(scene);
  std::vector<uint16_t> depth;
  std::vector<uint8_t> rgb;
  uint64_t seed = 0;
  for (auto _ : state) {
    sim.render_frame(++seed, &depth, &rgb);
    benchmark::DoNotOptimize(depth.data());
  }
}

void BM_IdealRenderOnly(benchmark::State& state, const std::string& scene) {
  auto sim = make(scene);
  proxfusion::sim::RenderOutput out;
  for (auto _ : state) {
    sim.render(&out);
    benchmark::DoNotOptimize(out.depth.data());
  }
}

void BM_FingerSample(benchmark::State& state) {
  auto sim = make("mug");
  for (auto _ : state) benchmark::DoNotOptimize(sim.sample_fingers());
}

BENCHMARK_CAPTURE(BM_RenderFrame, mug, std::string("mug"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderFrame, cubes, std::string("cubes"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_IdealRenderOnly, mug, std::string("mug"))->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FingerSample)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
