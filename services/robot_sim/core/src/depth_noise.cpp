#include "proxfusion/robot_sim/depth_noise.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace proxfusion::sim {

namespace {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

}  // namespace

DepthNoiseModel::DepthNoiseModel(const pb::DepthNoise& config, const Intrinsics& intrinsics)
    : config_(config), intrinsics_(intrinsics) {
  std::mt19937 rng(12345);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  normal_table_.resize(4096);
  lateral_table_.resize(4096);
  for (size_t i = 0; i < normal_table_.size(); ++i) {
    normal_table_[i] = normal(rng);
    lateral_table_[i] = static_cast<int8_t>(std::clamp(std::lround(normal(rng) * config_.lateral_px()), -8l, 8l));
  }
}

double DepthNoiseModel::axial_sigma(double z) const {
  const double d = z - config_.axial_z0();
  return config_.axial_a() + config_.axial_b() * d * d;
}

double DepthNoiseModel::quantisation_step(double z) const {
  return z * z / (config_.baseline() * intrinsics_.fx * config_.subpixel());
}

void DepthNoiseModel::ideal_to_mm(const RenderOutput& ideal, std::vector<uint16_t>* depth_mm) {
  depth_mm->resize(ideal.depth.size());
  for (size_t i = 0; i < ideal.depth.size(); ++i) {
    (*depth_mm)[i] = static_cast<uint16_t>(std::clamp(std::lround(ideal.depth[i] * 1000.0f), 0l, 65535l));
  }
}

void DepthNoiseModel::apply(const RenderOutput& ideal, uint64_t frame_seed, std::vector<uint16_t>* depth_mm,
                            std::vector<uint8_t>* rgb) const {
  const int w = ideal.width, h = ideal.height;
  depth_mm->assign(static_cast<size_t>(w) * h, 0);
  rgb->resize(ideal.rgb.size());
  if (!config_.enabled()) {
    ideal_to_mm(ideal, depth_mm);
    *rgb = ideal.rgb;
    return;
  }
  const float cos_start = static_cast<float>(std::cos(config_.grazing_start_deg() * M_PI / 180.0));
  const float cos_end = static_cast<float>(std::cos(config_.grazing_end_deg() * M_PI / 180.0));
  const float edge_jump = static_cast<float>(config_.edge_jump());
  const float edge_dropout = static_cast<float>(config_.edge_dropout());
  const float min_range = static_cast<float>(config_.min_range()), max_range = static_cast<float>(config_.max_range());
  const double disparity_scale = config_.baseline() * intrinsics_.fx * config_.subpixel();  // subpixel units * m
  const float color_sigma = static_cast<float>(config_.color_sigma());
  const uint64_t base = splitmix64(frame_seed);

  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t pixel = static_cast<size_t>(v) * w + u;
      const uint64_t r1 = splitmix64(base ^ (pixel * 0x2545f4914f6cdd1dull));
      const uint64_t r2 = splitmix64(r1);
      // Colour noise (three channels from r2).
      for (int c = 0; c < 3; ++c) {
        const float n = normal_table_[(r2 >> (12 * c)) & 4095];
        (*rgb)[3 * pixel + c] =
            static_cast<uint8_t>(std::clamp(static_cast<float>(ideal.rgb[3 * pixel + c]) + color_sigma * n, 0.0f, 255.0f));
      }
      // Lateral jitter: where this pixel actually samples the surface.
      const int su = std::clamp(u + lateral_table_[r1 & 4095], 0, w - 1);
      const int sv = std::clamp(v + lateral_table_[(r1 >> 12) & 4095], 0, h - 1);
      const size_t source = static_cast<size_t>(sv) * w + su;
      const float z = ideal.depth[source];
      if (z <= 0.0f || z < min_range || z > max_range) continue;
      const float uniform = static_cast<float>((r1 >> 40) & 0xffffff) / 16777216.0f;
      // Grazing surfaces: the dot pattern smears and the return is lost.
      const float c = ideal.cos_view[source];
      if (c < cos_start) {
        const float p_drop = c <= cos_end ? 1.0f : (cos_start - c) / (cos_start - cos_end);
        if (uniform < p_drop) continue;
      }
      // Shadow behind a depth edge: a nearer neighbour hides this pixel from the projector.
      float nearest = z;
      if (su > 0 && ideal.depth[source - 1] > 0) nearest = std::min(nearest, ideal.depth[source - 1]);
      if (su + 1 < w && ideal.depth[source + 1] > 0) nearest = std::min(nearest, ideal.depth[source + 1]);
      if (sv > 0 && ideal.depth[source - w] > 0) nearest = std::min(nearest, ideal.depth[source - w]);
      if (sv + 1 < h && ideal.depth[source + w] > 0) nearest = std::min(nearest, ideal.depth[source + w]);
      if (z - nearest > edge_jump && uniform < edge_dropout) continue;
      // Axial noise, then quantisation in disparity.
      const double noisy = z + axial_sigma(z) * normal_table_[(r1 >> 24) & 4095];
      if (noisy <= 0.0) continue;
      const double disparity = std::round(disparity_scale / noisy);
      if (disparity <= 0.0) continue;
      const double quantised = disparity_scale / disparity;
      (*depth_mm)[pixel] = static_cast<uint16_t>(std::clamp(std::lround(quantised * 1000.0), 0l, 65535l));
    }
  }
}

}  // namespace proxfusion::sim
