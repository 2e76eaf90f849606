#include "proxfusion/robot_sim/reality_gap.h"

#include "proxfusion/robot_sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace proxfusion::sim {

namespace {

// Each source draws from a stream of its own (seed ^ salt), so that switching one source on or
// off leaves the others' draws as they were.
constexpr uint64_t kCameraSalt = 0x63616d6572610001ull;
constexpr uint64_t kArmSalt = 0x61726d0000000002ull;
constexpr uint64_t kFingerSalt = 0x66696e6765720003ull;

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Nearest-pixel read of a per-pixel channel; `fallback` outside the image.
template <class T>
T nearest(const std::vector<T>& channel, int width, int height, float x, float y, T fallback) {
  const int u = static_cast<int>(std::lround(x)), v = static_cast<int>(std::lround(y));
  if (u < 0 || v < 0 || u >= width || v >= height) return fallback;
  return channel[static_cast<size_t>(v) * width + u];
}

}  // namespace

CameraTruth CameraTruth::draw(const pb::CameraErrors* config, const Intrinsics& published, double edge_jump,
                              uint32_t seed) {
  CameraTruth truth;
  truth.published = truth.true_pinhole = published;
  truth.edge_jump = edge_jump;
  if (!config || !config->enabled()) return truth;
  truth.enabled = true;
  std::mt19937_64 rng(seed ^ kCameraSalt);
  std::normal_distribution<double> n(0.0, 1.0);
  const double focal = 1.0 + config->focal_sigma() * n(rng);
  const double aspect = config->aspect_sigma() * n(rng);
  truth.true_pinhole.fx = published.fx * focal;
  truth.true_pinhole.fy = published.fy * focal * (1.0 + aspect);
  truth.true_pinhole.cx = published.cx + config->principal_point_sigma_px() * n(rng);
  truth.true_pinhole.cy = published.cy + config->principal_point_sigma_px() * n(rng);
  truth.k1 = config->k1();
  truth.k2 = config->k2();
  truth.k3 = config->k3();
  truth.registration_du = config->registration_sigma_px() * n(rng);
  truth.registration_dv = config->registration_sigma_px() * n(rng);
  truth.depth_quadratic = config->depth_quadratic_sigma() * n(rng);
  truth.pattern_sigma_1m = config->pattern_sigma_1m();
  truth.pattern_cell_px = config->pattern_cell_px();
  truth.pattern_cells_u = static_cast<int>(std::ceil(published.width / truth.pattern_cell_px));
  truth.pattern_cells_v = static_cast<int>(std::ceil(published.height / truth.pattern_cell_px));
  truth.pattern.resize(static_cast<size_t>(truth.pattern_cells_u + 1) * (truth.pattern_cells_v + 1));
  for (float& corner : truth.pattern) corner = static_cast<float>(n(rng));
  truth.flying_pixel_fraction = config->flying_pixel_fraction();
  return truth;
}

Eigen::Vector2d CameraTruth::project_normalised(double x, double y) const {
  const double f = radial_factor(x * x + y * y);
  return {true_pinhole.fx * x * f + true_pinhole.cx, true_pinhole.fy * y * f + true_pinhole.cy};
}

Eigen::Vector2d CameraTruth::undistort_pixel(double u, double v) const {
  const double xd = (u - true_pinhole.cx) / true_pinhole.fx, yd = (v - true_pinhole.cy) / true_pinhole.fy;
  double x = xd, y = yd;
  // x = x_d / f(r(x)); converges in a few steps for distortions of a few per cent.
  for (int i = 0; i < 20; ++i) {
    const double f = radial_factor(x * x + y * y);
    x = xd / f;
    y = yd / f;
  }
  return {x, y};
}

double CameraTruth::pattern_at(double u, double v) const {
  if (pattern.empty()) return 0.0;
  const double gu = std::clamp(u / pattern_cell_px, 0.0, static_cast<double>(pattern_cells_u));
  const double gv = std::clamp(v / pattern_cell_px, 0.0, static_cast<double>(pattern_cells_v));
  const int iu = std::min(static_cast<int>(gu), pattern_cells_u - 1);
  const int iv = std::min(static_cast<int>(gv), pattern_cells_v - 1);
  const double fu = gu - iu, fv = gv - iv;
  const int stride = pattern_cells_u + 1;
  const auto at = [&](int a, int b) { return static_cast<double>(pattern[static_cast<size_t>(b) * stride + a]); };
  const double mixed = (1 - fv) * ((1 - fu) * at(iu, iv) + fu * at(iu + 1, iv)) +
                       fv * ((1 - fu) * at(iu, iv + 1) + fu * at(iu + 1, iv + 1));
  // A blend of independent N(0, 1) corners has a smaller variance between them: rescaled, every
  // pixel's value is N(0, 1), so pattern_sigma_1m is the sigma at every pixel, not just at corners.
  const double variance = ((1 - fu) * (1 - fu) + fu * fu) * ((1 - fv) * (1 - fv) + fv * fv);
  return mixed / std::sqrt(variance);
}

void CameraTruth::build_maps(int width, int height) const {
  const size_t n = static_cast<size_t>(width) * height;
  if (color_map_.size() == 2 * n) return;
  color_map_.resize(2 * n);
  depth_map_.resize(2 * n);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const size_t p = static_cast<size_t>(v) * width + u;
      // The true lens bends the ray to pixel (u, v); the pinhole render holds that ray at
      // fx x + cx. The depth channel sees the colour's view (u + du, v + dv).
      const Eigen::Vector2d ray = undistort_pixel(u, v);
      color_map_[2 * p] = static_cast<float>(true_pinhole.fx * ray.x() + true_pinhole.cx);
      color_map_[2 * p + 1] = static_cast<float>(true_pinhole.fy * ray.y() + true_pinhole.cy);
      const Eigen::Vector2d depth_ray = undistort_pixel(u + registration_du, v + registration_dv);
      depth_map_[2 * p] = static_cast<float>(true_pinhole.fx * depth_ray.x() + true_pinhole.cx);
      depth_map_[2 * p + 1] = static_cast<float>(true_pinhole.fy * depth_ray.y() + true_pinhole.cy);
    }
  }
}

void CameraTruth::apply(const RenderOutput& pinhole, uint64_t frame_seed, RenderOutput* out) const {
  const int w = pinhole.width, h = pinhole.height;
  out->reset(w, h);
  build_maps(w, h);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t p = static_cast<size_t>(v) * w + u;
      // Colour: bilinear in the pinhole render (what a lens and a sensor's pixel area do).
      const float cxs = color_map_[2 * p], cys = color_map_[2 * p + 1];
      const int iu = static_cast<int>(std::floor(cxs)), iv = static_cast<int>(std::floor(cys));
      if (iu >= 0 && iv >= 0 && iu + 1 < w && iv + 1 < h) {
        const float fu = cxs - iu, fv = cys - iv;
        const size_t q = static_cast<size_t>(iv) * w + iu;
        for (int c = 0; c < 3; ++c) {
          const float value = (1 - fv) * ((1 - fu) * pinhole.rgb[3 * q + c] + fu * pinhole.rgb[3 * (q + 1) + c]) +
                              fv * ((1 - fu) * pinhole.rgb[3 * (q + w) + c] + fu * pinhole.rgb[3 * (q + w + 1) + c]);
          out->rgb[3 * p + c] = static_cast<uint8_t>(std::clamp(value + 0.5f, 0.0f, 255.0f));
        }
      }
      const float dx = depth_map_[2 * p], dy = depth_map_[2 * p + 1];
      const float z = nearest(pinhole.depth, w, h, dx, dy, 0.0f);
      out->id[p] = nearest(pinhole.id, w, h, dx, dy, kNoItem);
      out->cos_view[p] = nearest(pinhole.cos_view, w, h, dx, dy, 0.0f);
      if (z > 0.0f) out->depth[p] = static_cast<float>(biased_depth(z, u, v));
    }
  }
  if (flying_pixel_fraction <= 0.0) return;
  // Flying pixels: where the neighbourhood spans a depth edge, the correlation window mixes the
  // two surfaces; decided per frame.
  const std::vector<float> depth = out->depth;
  const uint64_t base = splitmix64(frame_seed ^ kCameraSalt);
  const auto jump = static_cast<float>(edge_jump);
  for (int v = 1; v + 1 < h; ++v) {
    for (int u = 1; u + 1 < w; ++u) {
      const size_t p = static_cast<size_t>(v) * w + u;
      if (depth[p] <= 0.0f) continue;
      float lo = depth[p], hi = depth[p];
      for (const size_t q : {p - 1, p + 1, p - w, p + w}) {
        if (depth[q] <= 0.0f) continue;
        lo = std::min(lo, depth[q]);
        hi = std::max(hi, depth[q]);
      }
      if (hi - lo <= jump) continue;
      const uint64_t r = splitmix64(base ^ (p * 0x2545f4914f6cdd1dull));
      const double pick = static_cast<double>(r >> 40) / 16777216.0;
      if (pick >= flying_pixel_fraction) continue;
      const float mix = static_cast<float>(r & 0xffffff) / 16777216.0f;
      out->depth[p] = lo + mix * (hi - lo);
    }
  }
}

ArmTruth ArmTruth::draw(const pb::ArmErrors* config, uint32_t seed) {
  ArmTruth truth;
  if (!config || !config->enabled()) return truth;
  truth.enabled = true;
  std::mt19937_64 rng(seed ^ kArmSalt);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 3; ++i) truth.offset[i] = config->offset_sigma() * n(rng);
  for (int i = 0; i < 9; ++i) truth.gradient.data()[i] = config->gradient_sigma() * n(rng);
  if (config->has_reference()) {
    truth.reference = Vector3(config->reference().x(), config->reference().y(), config->reference().z());
  }
  const double sigma = config->rotation_sigma_deg() * M_PI / 180.0;
  const Vector3 small(sigma * n(rng), sigma * n(rng), sigma * n(rng));
  truth.rotation = small.norm() > 0 ? Eigen::AngleAxisd(small.norm(), small.normalized()).toRotationMatrix()
                                    : Eigen::Matrix3d::Identity();
  truth.width_offset = config->width_offset_sigma() * n(rng);
  truth.width_scale = config->width_scale_sigma() * n(rng);
  return truth;
}

Isometry3 ArmTruth::true_pose(const Isometry3& reported) const {
  if (!enabled) return reported;
  Isometry3 truth = reported;
  const Vector3 p = reported.translation();
  truth.translation() = p + offset + gradient * (p - reference);
  truth.linear() = rotation * reported.linear();
  return truth;
}

Isometry3 ArmTruth::reported_pose(const Isometry3& truth) const {
  if (!enabled) return truth;
  Isometry3 reported = truth;
  reported.translation() = reported_position(truth.translation());
  reported.linear() = rotation.transpose() * truth.linear();
  return reported;
}

Vector3 ArmTruth::reported_point(const Vector3& truth, const Vector3& lever) const {
  if (!enabled) return truth;
  // The true hand point is the true tool centre plus the lever turned by the rotation error.
  return reported_position(truth - rotation * lever) + lever;
}

Vector3 ArmTruth::reported_position(const Vector3& truth) const {
  if (!enabled) return truth;
  // p_true = p + offset + G (p - ref)  =>  (I + G) p = p_true - offset + G ref.
  return (Eigen::Matrix3d::Identity() + gradient).lu().solve(truth - offset + gradient * reference);
}

FingerTruth FingerTruth::draw(const pb::FingerErrors* config, int sensors, uint32_t seed) {
  FingerTruth truth;
  truth.drift_per_s.assign(static_cast<size_t>(sensors), 0.0);
  if (!config || !config->enabled()) return truth;
  truth.enabled = true;
  std::mt19937_64 rng(seed ^ kFingerSalt);
  std::normal_distribution<double> n(0.0, 1.0);
  for (double& drift : truth.drift_per_s) drift = config->drift_sigma_per_min() / 60.0 * n(rng);
  truth.cross_talk = config->cross_talk();
  truth.incidence_exponent = config->incidence_exponent();
  return truth;
}

}  // namespace proxfusion::sim
