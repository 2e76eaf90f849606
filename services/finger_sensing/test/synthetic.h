#pragma once
// Synthetic sensor data for the finger_sensing tests: one sensor moved along its axis toward a
// surface (continuously or stop-and-go), read through the sensor model of issue 6.
#include <optional>
#include <random>
#include <vector>

#include "proxfusion/finger_sensing/sensor_model.h"
#include "proxfusion/robot/gripper_model.h"

namespace proxfusion::finger_sensing::testing {

constexpr StampNs kSamplePeriodNs = 10'000'000;  // the board's 10 ms loop

/// Axial positions of the sensor (m) at each 10 ms sample.
struct Motion {
  std::vector<double> positions;
};

/// Constant speed from `start` for `samples` samples.
inline Motion continuous_motion(double start_m, double speed_m_s, size_t samples) {
  Motion motion;
  for (size_t k = 0; k < samples; ++k) motion.positions.push_back(start_m + speed_m_s * 1e-2 * static_cast<double>(k));
  return motion;
}

/// Stop-and-go, as behaviours move the hand: a step of `step_m` at `speed_m_s`, then `dwell`
/// samples standing still (waiting for completion), repeated until `end_m`.
inline Motion stop_and_go_motion(double start_m, double end_m, double step_m, double speed_m_s, size_t dwell) {
  Motion motion;
  double s = start_m;
  const double per_sample = speed_m_s * 1e-2;
  while (s < end_m) {
    const double target = std::min(end_m, s + step_m);
    while (s < target) {
      s = std::min(target, s + per_sample);
      motion.positions.push_back(s);
    }
    for (size_t k = 0; k < dwell; ++k) motion.positions.push_back(s);
  }
  return motion;
}

/// The counts a sensor reads along `motion` with a surface at axial position `surface_m`
/// (distance = surface - position; negative: the pad is compressed).
inline std::vector<uint32_t> counts_along(const SensorModel& model, const Motion& motion, double surface_m,
                                          double reflectivity, double cos_incidence, std::mt19937_64& rng) {
  std::vector<uint32_t> counts;
  for (double s : motion.positions) {
    const SurfaceView view{to_centimetres(surface_m - s), reflectivity, cos_incidence};
    counts.push_back(draw_count(model, view, rng));
  }
  return counts;
}

/// First sample at which the pad touches the surface.
inline std::optional<size_t> true_contact_index(const Motion& motion, double surface_m) {
  for (size_t k = 0; k < motion.positions.size(); ++k) {
    if (motion.positions[k] >= surface_m) return k;
  }
  return std::nullopt;
}

}  // namespace proxfusion::finger_sensing::testing

#include "proxfusion/common/geometry.h"

namespace proxfusion::finger_sensing::testing {

/// An axis-aligned box in the base frame (a cube, the table top), with its IR reflectivity.
struct Box {
  Vector3 min;
  Vector3 max;
  double reflectivity = 1.0;
};

/// What a sensor at X_BaseSensor, looking along its +z, sees of `box`: the distance to the face its
/// axis enters (negative: the pad is pushed into the box by that much) and the incidence; nothing
/// when the axis misses it or the box is farther than max_range_m.
inline std::optional<SurfaceView> view_of(const Box& box, const Isometry3& X_BaseSensor, double max_range_m = 0.08) {
  const Vector3 p = X_BaseSensor.translation();
  const Vector3 d = X_BaseSensor.linear().col(2);
  double t_enter = -1e9, t_exit = 1e9;
  int enter_axis = -1;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (p[k] < box.min[k] || p[k] > box.max[k]) return std::nullopt;
      continue;
    }
    double t0 = (box.min[k] - p[k]) / d[k];
    double t1 = (box.max[k] - p[k]) / d[k];
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_enter) {
      t_enter = t0;
      enter_axis = k;
    }
    t_exit = std::min(t_exit, t1);
  }
  if (enter_axis < 0 || t_enter > t_exit || t_exit < 0.0 || t_enter > max_range_m) return std::nullopt;
  return SurfaceView{to_centimetres(t_enter), box.reflectivity, std::abs(d[enter_axis])};
}

/// The counts of all sensors for the tool at X_BaseTool, pads `width` apart, among `boxes`
/// (the nearest box along each axis counts).
inline Counts counts_for(const std::array<SensorModel, kSensors>& models, const robot::GripperGeometry& geometry,
                         const Isometry3& X_BaseTool, double width, const std::vector<Box>& boxes,
                         std::mt19937_64& rng) {
  const auto poses = robot::sensor_poses(geometry, X_BaseTool, width);
  Counts counts{};
  for (int i = 0; i < kSensors; ++i) {
    std::optional<SurfaceView> nearest;
    for (const Box& box : boxes) {
      const auto view = view_of(box, poses[i]);
      if (view && (!nearest || view->distance_cm < nearest->distance_cm)) nearest = view;
    }
    counts[i] = draw_count(models[i], nearest, rng);
  }
  return counts;
}

}  // namespace proxfusion::finger_sensing::testing
