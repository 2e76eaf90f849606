#include "proxfusion/exploration/handle_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "exploration.pb.h"
#include "proxfusion/exploration/readings.h"

namespace proxfusion::exploration {

namespace {

using Averaged = AveragedReading;

bool is_inner(int sensor) { return !robot::is_tip(sensor); }

// The median valid reading of a sensor set, or nothing when none is valid. Algorithm 2 takes the
// largest; a sensor at the handle's lower or upper edge sees part body, part handle and reads
// long, and the median is not pulled by it.
std::optional<double> side_reading(const Averaged& a, const std::array<int, 3>& sensors) {
  std::vector<double> x;
  for (int i : sensors) {
    if (a.valid[i]) x.push_back(a.x[i]);
  }
  if (x.empty()) return std::nullopt;
  std::sort(x.begin(), x.end());
  return x.size() % 2 ? x[x.size() / 2] : 0.5 * (x[x.size() / 2 - 1] + x[x.size() / 2]);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

class Stopped {};  // a step that ends the behaviour with a result (not an exception to the caller)

}  // namespace

bool fit_circle(const std::vector<Eigen::Vector2d>& points, Eigen::Vector2d* centre, double* radius) {
  if (points.size() < 3) return false;
  // x² + y² = 2 a x + 2 b y + c, linear in (a, b, c); centred on the mean for conditioning.
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::MatrixXd A(points.size(), 3);
  Eigen::VectorXd rhs(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d q = points[i] - mean;
    A(static_cast<Eigen::Index>(i), 0) = 2.0 * q.x();
    A(static_cast<Eigen::Index>(i), 1) = 2.0 * q.y();
    A(static_cast<Eigen::Index>(i), 2) = 1.0;
    rhs(static_cast<Eigen::Index>(i)) = q.squaredNorm();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const auto& sv = svd.singularValues();
  if (sv(2) < 1e-9 * std::max(1.0, sv(0))) return false;  // collinear
  const Eigen::Vector3d abc = svd.solve(rhs);
  *centre = mean + abc.head<2>();
  *radius = std::sqrt(std::max(0.0, abc(2) + abc.head<2>().squaredNorm()));
  return std::isfinite(*radius);
}

HandleSearchResult find_handle(Hand& hand, const Vector3& estimate, const HandleSearchParameters& p,
                               bool stop_at_handle) {
  HandleSearchResult result;
  const double start_tip_z = estimate.z() + 0.5 * p.cup_height + p.approach_clearance;
  const auto tool_at = [&](double x, double y, double tip_z, double yaw) {
    return robot::tool_pose_pointing_down(Vector3(x, y, tip_z + p.gripper.finger_length), yaw);
  };
  const auto move = [&](const Isometry3& X, double speed) {
    ++result.motions;
    const MotionOutcome outcome = hand.move_to(X, speed);
    if (outcome == MotionOutcome::kCollision) {
      result.message = "the arm reported a collision";
      throw Stopped{};
    }
    if (outcome == MotionOutcome::kRejected || outcome == MotionOutcome::kPreempted) {
      result.message = "the arm did not take a motion (outside its workspace, or preempted)";
      throw Stopped{};
    }
  };
  const auto read = [&](const char* when) {
    const Averaged a = average_readings(hand.finger_samples(std::max(1, p.samples_per_step)));
    if (a.any_contact) {
      // Something touches a pad or a tip: going on would push the cup.
      result.contacts = 1;
      result.message = std::string("contact while ") + when + "; stopped so as not to push the cup";
      throw Stopped{};
    }
    return a;
  };
  // Proximity points of the inner sensors (the tips see the table).
  const auto keep_scan = [&](const Averaged& a) {
    for (int i = 0; i < robot::kSensorCount; ++i) {
      if (!is_inner(i) || !a.valid[i]) continue;
      result.scan.push_back(
          {robot::measured_point(a.S[i], a.x[i]), robot::finger_of(i) == robot::Finger::kLeft ? 0 : 1, i, a.stamp});
    }
  };

  try {
    // 0. A hand left low (a goal cut short) goes straight up first, so the move over the cup
    //    sweeps through nothing.
    const Isometry3 now = hand.tool_pose();
    const double now_tip_z = now.translation().z() - p.gripper.finger_length;
    const double yaw0 = 0.0;
    if (now_tip_z < start_tip_z) {
      move(robot::tool_pose_pointing_down(
               Vector3(now.translation().x(), now.translation().y(), start_tip_z + p.gripper.finger_length),
               std::atan2(now.linear()(1, 0), now.linear()(0, 0))),
           p.fast_speed);
    }
    // 1. Over the cup, open, and down until the tips see the table at eps_table.
    move(tool_at(estimate.x(), estimate.y(), start_tip_z, yaw0), p.fast_speed);
    ++result.motions;
    if (hand.set_gripper(p.open_width, false, 0.1) == MotionOutcome::kRejected) {
      result.message = "the gripper cannot open to " + std::to_string(p.open_width) + " m";
      return result;
    }
    double tip_z = start_tip_z;
    const double lowest_tip_z = estimate.z() - p.cup_height;  // the table cannot be lower than this
    bool at_table = false;
    for (int step = 0; step < p.max_descend_steps; ++step) {
      const Averaged a = read("lowering around the cup");
      const bool seen = a.valid[robot::kLeftTip] || a.valid[robot::kRightTip];
      const double d = std::min(a.x[robot::kLeftTip], a.x[robot::kRightTip]);
      if (seen && d <= p.eps_table) {
        result.table_height = tip_z - d;
        at_table = true;
        break;
      }
      const double dz = seen ? std::clamp(d - p.eps_table, 0.0005, p.descend_step) : 0.01;
      if (tip_z - dz < lowest_tip_z) break;
      tip_z -= dz;
      move(tool_at(estimate.x(), estimate.y(), tip_z, yaw0), seen ? p.slow_speed : p.fast_speed);
    }
    if (!at_table) {
      result.message = "the tip sensors did not see the table below the cup";
      throw Stopped{};
    }

    // 2-3. Turn about the cup's axis, measuring the slice between the fingers at each step.
    const double step = stop_at_handle ? p.turn_step : p.scan_step;
    // The last step lands on the sweep itself (180° in 9° steps is 20 steps, though 20 θ rounds
    // to a hair over π): two fingers over 0–180° inclusive see the whole circle.
    const int steps = static_cast<int>(std::floor(p.sweep / step + 1e-3));
    std::vector<Eigen::Vector2d> body;                  // points of the cup's body, for its axis
    std::vector<double> body_slices;                    // slices without the handle: the body as these sensors see it
    std::optional<std::pair<double, double>> previous;  // x_left, x_right of the last step
    bool handle_left = false;
    for (int k = 0; k <= steps; ++k) {
      const double angle = k * step;
      if (k > 0) move(tool_at(estimate.x(), estimate.y(), tip_z, yaw0 + angle), p.slow_speed);
      hand.report(stop_at_handle ? "find_handle" : "scan", k + 1);
      const Averaged a = read("turning around the cup");
      keep_scan(a);
      const auto x_left = side_reading(a, p.left_sensors), x_right = side_reading(a, p.right_sensors);
      bool handle_here = false;
      if (x_left && x_right) {
        const double slice = a.gripper_width - *x_left - *x_right;
        result.slice_width = std::max(result.slice_width, slice);
        // The handle widens the slice by its protrusion. Compared with the body as these sensors
        // measure it (any reflectivity bias of Equation 1 is in both), once a few slices are in.
        const double body_slice = body_slices.size() >= 3 ? median(body_slices) : p.body_width;
        handle_here = slice >= body_slice + p.handle_margin;
        if (!handle_here) body_slices.push_back(slice);
        if (handle_here && !result.found) {
          // The handle's side: the one whose reading fell since the last step (the handle came
          // between that finger and the body); at the first step, the one that reads the smaller
          // distance (Algorithm 2's rule, which needs the cup centred between the fingers).
          handle_left = previous ? (previous->first - *x_left) > (previous->second - *x_right) : *x_left < *x_right;
          Vector3 sum = Vector3::Zero();
          int n = 0;
          for (int i : handle_left ? p.left_sensors : p.right_sensors) {
            if (!a.valid[i]) continue;
            sum += robot::measured_point(a.S[i], a.x[i]);
            ++n;
          }
          result.found = true;
          result.handle_point = sum / n;
          result.found_at = angle;
        }
      }
      if (x_left && x_right) previous = std::make_pair(*x_left, *x_right);
      // The body: every inner reading of a step without the handle, the far side's of one with it.
      for (int i = 0; i < robot::kSensorCount; ++i) {
        if (!is_inner(i) || !a.valid[i]) continue;
        if (handle_here && (robot::finger_of(i) == robot::Finger::kLeft) == handle_left) continue;
        body.push_back(robot::measured_point(a.S[i], a.x[i]).head<2>());
      }
      if (result.found && stop_at_handle) break;
    }
    // The cup's axis from its body, refitted without the points farthest off the first circle.
    Eigen::Vector2d centre = estimate.head<2>();
    double radius = 0.0;
    if (fit_circle(body, &centre, &radius)) {
      std::vector<Eigen::Vector2d> inliers;
      for (const auto& q : body) {
        if (std::abs((q - centre).norm() - radius) < 0.005) inliers.push_back(q);
      }
      Eigen::Vector2d refined;
      double refined_radius;
      if (inliers.size() >= 6 && fit_circle(inliers, &refined, &refined_radius)) centre = refined;
    }
    result.axis = Vector3(centre.x(), centre.y(), result.table_height);
    result.completed = true;
    if (result.found) {
      result.bearing = std::atan2(result.handle_point.y() - centre.y(), result.handle_point.x() - centre.x());
      result.message = "handle found after turning " + std::to_string(result.found_at * 180.0 / M_PI) + " deg";
    } else {
      result.message = "no slice wider than the body by the handle (widest " + std::to_string(result.slice_width) +
                       " m, body " + std::to_string(body_slices.empty() ? 0.0 : median(body_slices)) + " m) in " +
                       std::to_string(p.sweep * 180.0 / M_PI) + " deg";
    }
  } catch (const Stopped&) {
    result.found = false;
  }
  // 4. Straight up, clear of the cup, whatever happened (a cancel throws past this: the next goal
  //    starts by lifting).
  const Isometry3 end = hand.tool_pose();
  if (end.translation().z() - p.gripper.finger_length < start_tip_z) {
    ++result.motions;
    hand.move_to(robot::tool_pose_pointing_down(
                     Vector3(end.translation().x(), end.translation().y(), start_tip_z + p.gripper.finger_length),
                     std::atan2(end.linear()(1, 0), end.linear()(0, 0))),
                 p.slow_speed);
  }
  return result;
}

HandleSearchParameters handle_search_parameters(const pb::ExplorationConfig& config) {
  const auto& c = config.handle_search();
  HandleSearchParameters p;
  p.open_width = c.open_width();
  p.cup_height = c.cup_height();
  p.approach_clearance = c.approach_clearance();
  p.eps_table = c.eps_table();
  p.descend_step = c.descend_step();
  p.fast_speed = c.fast_speed();
  p.slow_speed = c.slow_speed();
  p.turn_step = c.turn_step();
  p.scan_step = c.scan_step();
  p.sweep = c.sweep();
  p.body_width = c.body_width();
  p.handle_margin = c.handle_margin();
  if (c.left_sensors_size() == 3) std::copy(c.left_sensors().begin(), c.left_sensors().end(), p.left_sensors.begin());
  if (c.right_sensors_size() == 3) {
    std::copy(c.right_sensors().begin(), c.right_sensors().end(), p.right_sensors.begin());
  }
  for (int i : p.left_sensors) {
    if (i < 0 || i > 6) throw std::invalid_argument("handle_search.left_sensors: inner left sensors are 0..6");
  }
  for (int i : p.right_sensors) {
    if (i < 8 || i > 14) throw std::invalid_argument("handle_search.right_sensors: inner right sensors are 8..14");
  }
  p.samples_per_step = static_cast<int>(c.samples_per_step());
  p.max_descend_steps = static_cast<int>(c.max_descend_steps());
  p.gripper = robot::from_proto(config.gripper());
  return p;
}

std::string FindHandleBehaviour::check(const BehaviourRequest& request) const {
  if (p_.open_width > p_.gripper.max_width + 1e-9) return "handle_search.open_width is wider than the gripper opens";
  if (request.estimate.head<2>().norm() <= 0.0) return "no estimate of the cup's position";
  return "";
}

namespace {

BehaviourOutcome to_outcome(const HandleSearchResult& r) {
  BehaviourOutcome out;
  out.succeeded = r.found;
  out.message = r.message;
  out.attempts = 1;
  out.motions = r.motions;
  if (r.found) {
    out.points["handle"] = r.handle_point;
    out.values["bearing"] = r.bearing;
    out.values["found_at"] = r.found_at;
  }
  out.points["axis"] = r.axis;
  out.values["slice_width"] = r.slice_width;
  out.values["table_height"] = r.table_height;
  out.values["contacts"] = r.contacts;
  out.scan = r.scan;
  return out;
}

}  // namespace

BehaviourOutcome FindHandleBehaviour::run(Hand& hand, const BehaviourRequest& request) const {
  return to_outcome(find_handle(hand, request.estimate, p_, true));
}

BehaviourOutcome ScanObjectBehaviour::run(Hand& hand, const BehaviourRequest& request) const {
  const HandleSearchResult r = find_handle(hand, request.estimate, p_, false);
  BehaviourOutcome out = to_outcome(r);
  // A scan succeeds when it turned the whole way; whether it saw a handle is in its points.
  out.succeeded = r.completed;
  return out;
}

}  // namespace proxfusion::exploration
