#include "proxfusion/robot_sim/finger_sensor_model.h"

#include <algorithm>
#include <cmath>

namespace proxfusion::sim {

FingerSensorModel::FingerSensorModel(const pb::FingerSensorModel& config) : config_(config) {
  // A board keeps its sensors: the per-sensor spreads come from the board seed, not the trial.
  std::mt19937_64 rng(config.board_seed());
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> base(config.c_min(), config.c_max());
  for (auto& p : parameters_) {
    p.a = config.a() * (1.0 + config.a_spread() * unit(rng));
    p.b = config.b() + config.b_spread() * unit(rng);
    p.c = base(rng);
  }
  directions_.push_back(Eigen::Vector3d::UnitZ());
  const double half = config.cone_half_angle_deg() * M_PI / 180.0;
  for (uint32_t k = 0; k < config.cone_rays(); ++k) {
    const double azimuth = 2.0 * M_PI * k / config.cone_rays();
    directions_.emplace_back(std::sin(half) * std::cos(azimuth), std::sin(half) * std::sin(azimuth), std::cos(half));
  }
  // Range: where the reference surface's signal falls to the base noise.
  max_range_ = 0.01 * std::log(std::max(config.noise_base(), 1.0) / config.a()) / std::log(config.b()) + 0.005;
}

double FingerSensorModel::expected_count(int sensor, const std::vector<std::optional<RayReturn>>& rays) const {
  const SensorParameters& p = parameters_[sensor];
  double signal = 0.0;
  for (const auto& ray : rays) {
    if (!ray) continue;
    const double x_cm = ray->distance * 100.0;
    // Pressed into the pad: the surface still nears the emitter, but the elastomer yields
    // little, so the effective optical distance changes more slowly.
    const double x_eff = x_cm >= 0.0 ? x_cm : config_.contact_slope() * x_cm;
    signal += ray->reflectivity * std::max(0.0, ray->cos_incidence) * p.a * std::pow(p.b, x_eff);
  }
  if (!rays.empty()) signal /= static_cast<double>(rays.size());
  return p.c + signal;
}

uint32_t FingerSensorModel::sample(int sensor, const std::vector<std::optional<RayReturn>>& rays,
                                   std::mt19937_64& rng) const {
  const double expected = expected_count(sensor, rays);
  const double sigma = config_.noise_base() + config_.noise_relative() * (expected - parameters_[sensor].c);
  std::normal_distribution<double> noise(0.0, std::max(sigma, 0.0));
  const double y = std::clamp(expected + noise(rng), 0.0, config_.saturation());
  return static_cast<uint32_t>(std::lround(y));
}

}  // namespace proxfusion::sim
