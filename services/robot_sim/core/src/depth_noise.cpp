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
    const float mm = ideal.depth[i] * 1000.0f + 0.5f;
    (*depth_mm)[i] = mm <= 0.0f ? 0 : (mm >= 65535.0f ? 65535 : static_cast<uint16_t>(mm));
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
  const double disparity_scale = config_.baseline() * intrinsics_.fx * config_.subpixel();  // sub-pixel steps * m
  const float color_sigma = static_cast<float>(config_.color_sigma());
  const uint64_t base = splitmix64(frame_seed);

  // Colour: a sequential xorshift stream (cheap; its quality is ample for sensor noise).
  uint64_t stream = base | 1;
  const size_t n = static_cast<size_t>(w) * h;
  for (size_t pixel = 0; pixel < n; ++pixel) {
    stream ^= stream << 13;
    stream ^= stream >> 7;
    stream ^= stream << 17;
    for (int c = 0; c < 3; ++c) {
      const float noisy =
          static_cast<float>(ideal.rgb[3 * pixel + c]) + color_sigma * normal_table_[(stream >> (12 * c)) & 4095];
      (*rgb)[3 * pixel + c] = static_cast<uint8_t>(noisy < 0.f ? 0.f : (noisy > 255.f ? 255.f : noisy + 0.5f));
    }
  }
  const float axial_a = static_cast<float>(config_.axial_a()), axial_b = static_cast<float>(config_.axial_b());
  const float axial_z0 = static_cast<float>(config_.axial_z0());
  const float scale = static_cast<float>(disparity_scale);
  const float* depth = ideal.depth.data();
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t pixel = static_cast<size_t>(v) * w + u;
      // One hash a pixel: 12 bits each for the lateral offsets and the axial noise, 24 for a uniform.
      const uint64_t r1 = splitmix64(base ^ (pixel * 0x2545f4914f6cdd1dull));
      // Lateral jitter: where this pixel actually samples the surface.
      const int su = std::clamp(u + lateral_table_[r1 & 4095], 0, w - 1);
      const int sv = std::clamp(v + lateral_table_[(r1 >> 12) & 4095], 0, h - 1);
      const size_t source = static_cast<size_t>(sv) * w + su;
      const float z = depth[source];
      if (z <= 0.0f || z < min_range || z > max_range) continue;
      const float uniform = static_cast<float>((r1 >> 40) & 0xffffff) * (1.0f / 16777216.0f);
      // Grazing surfaces: the dot pattern smears and the return is lost.
      const float c = ideal.cos_view[source];
      if (c < cos_start) {
        const float p_drop = c <= cos_end ? 1.0f : (cos_start - c) / (cos_start - cos_end);
        if (uniform < p_drop) continue;
      }
      // Shadow behind a depth edge: a nearer neighbour hides this pixel from the projector
      // (0 = nothing there, which never hides anything).
      float nearest = z;
      const auto nearer = [&](size_t q) {
        const float d = depth[q];
        if (d > 0.0f && d < nearest) nearest = d;
      };
      if (su > 0) nearer(source - 1);
      if (su + 1 < w) nearer(source + 1);
      if (sv > 0) nearer(source - w);
      if (sv + 1 < h) nearer(source + w);
      if (z - nearest > edge_jump && uniform < edge_dropout) continue;
      // Axial noise, then quantisation in disparity (rounded to the nearest sub-pixel step).
      const float dz = z - axial_z0;
      const float noisy = z + (axial_a + axial_b * dz * dz) * normal_table_[(r1 >> 24) & 4095];
      if (noisy <= 0.0f) continue;
      const float disparity = static_cast<float>(static_cast<int32_t>(scale / noisy + 0.5f));
      if (disparity <= 0.0f) continue;
      const float quantised_mm = 1000.0f * scale / disparity;
      (*depth_mm)[pixel] = quantised_mm >= 65535.0f ? 65535 : static_cast<uint16_t>(quantised_mm + 0.5f);
    }
  }
}

}  // namespace proxfusion::sim
