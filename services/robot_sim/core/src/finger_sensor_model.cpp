#include "proxfusion/robot_sim/finger_sensor_model.h"

#include <algorithm>
#include <cmath>

namespace proxfusion::sim {

FingerSensorModel::FingerSensorModel(const pb::FingerSensorModel& config)
    : config_(config),
      model_(robot::from_proto(config)),
      // A board keeps its sensors: the per-sensor spreads come from the board seed, not the trial.
      parameters_(robot::draw_board(model_, config.board_seed())) {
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
    signal += robot::proximity_signal(p, model_.contact_slope,
                                      robot::SurfaceView{ray->distance * 100.0, ray->reflectivity, ray->cos_incidence});
  }
  if (!rays.empty()) signal /= static_cast<double>(rays.size());
  return p.c + signal;
}

uint32_t FingerSensorModel::sample(int sensor, const std::vector<std::optional<RayReturn>>& rays,
                                   std::mt19937_64& rng) const {
  return robot::draw_count(parameters_[sensor], model_, expected_count(sensor, rays), rng);
}

}  // namespace proxfusion::sim
