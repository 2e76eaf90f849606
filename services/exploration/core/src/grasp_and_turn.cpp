#include "proxfusion/exploration/grasp_and_turn.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>

#include "exploration.pb.h"

namespace proxfusion::exploration {

namespace {

class Failed {};  // a step that ends the behaviour; the result's message says why

std::string mm(double metres) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f mm", metres * 1000.0);
  return text;
}

std::string deg(double radians) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f deg", radians * 180.0 / M_PI);
  return text;
}

// A sensor's mean valid reading over samples (valid when most samples are).
std::optional<double> mean_reading(const std::vector<FingerReading>& samples, int sensor) {
  double sum = 0.0;
  int n = 0;
  for (const auto& s : samples) {
    if (!s.valid[sensor]) continue;
    sum += s.x[sensor];
    ++n;
  }
  if (2 * n <= static_cast<int>(samples.size())) return std::nullopt;
  return sum / n;
}

// The median of a finger's handle-facing sensors' readings; nothing when none sees a surface.
std::optional<double> side_reading(const std::vector<FingerReading>& samples, const std::array<int, 4>& sensors) {
  std::vector<double> x;
  for (int i : sensors) {
    if (const auto r = mean_reading(samples, i)) x.push_back(*r);
  }
  if (x.empty()) return std::nullopt;
  std::sort(x.begin(), x.end());
  return x.size() % 2 ? x[x.size() / 2] : 0.5 * (x[x.size() / 2 - 1] + x[x.size() / 2]);
}

// Any inner sensor of the finger (0-6 left, 8-14 right) in contact in any sample.
bool pad_contact(const std::vector<FingerReading>& samples, robot::Finger finger) {
  const int first = finger == robot::Finger::kLeft ? 0 : 8;
  for (const auto& s : samples) {
    for (int i = first; i < first + 7; ++i) {
      if (s.contact[i]) return true;
    }
  }
  return false;
}

bool any_contact(const std::vector<FingerReading>& samples) {
  for (const auto& s : samples) {
    for (bool c : s.contact) {
      if (c) return true;
    }
  }
  return false;
}

}  // namespace

GraspAndTurnResult grasp_and_turn(Hand& hand, const Vector3& handle, const Eigen::Vector2d& axis, double turn,
                                  double lift, const GraspParameters& p) {
  GraspAndTurnResult result;
  const Eigen::Vector2d out = handle.head<2>() - axis;  // from the axis to the handle, base
  double bearing = std::atan2(out.y(), out.x());        // of the grasp about the axis; re-aimed at step 3
  // The fingers' centre, from the axis: the handle's radial middle, or nearer the body no more
  // than leaves the fingers (finger_width across, along the radius) clear of its outline.
  const double reach =
      std::max(out.norm() - 0.5 * p.handle_depth, p.body_radius + 0.5 * p.gripper.finger_width + p.body_clearance);
  const double grasp_tip_z = handle.z() - p.tip_below_estimate;
  const double approach_tip_z = grasp_tip_z + p.cup_height + p.approach_clearance;
  const int samples = std::max(1, p.samples_per_step);
  // The tool turned `angle` about the cup's axis from the grasp, its tips at `tip_z`: the
  // fingers' centre `reach` out along the bearing, the closing axis tangent to the circle.
  const auto tool_at = [&](double angle, double tip_z) {
    const double b = bearing + angle;
    const Vector3 p_BaseTool(axis.x() + reach * std::cos(b), axis.y() + reach * std::sin(b),
                             tip_z + p.gripper.finger_length);
    return robot::tool_pose_pointing_down(p_BaseTool, b + 0.5 * M_PI);
  };
  const auto move = [&](const Isometry3& X, double speed, const std::string& while_doing) {
    ++result.motions;
    const MotionOutcome outcome = hand.move_to(X, speed);
    if (outcome == MotionOutcome::kCollision) {
      result.message = "collision while " + while_doing;
      throw Failed{};
    }
    if (outcome == MotionOutcome::kRejected || outcome == MotionOutcome::kPreempted) {
      result.message =
          "the arm did not take the motion while " + while_doing + " (outside its workspace, or preempted)";
      throw Failed{};
    }
  };
  const auto tip_z_now = [&] { return hand.tool_pose().translation().z() - p.gripper.finger_length; };
  const auto yaw_now = [&] {
    const Isometry3 X = hand.tool_pose();
    return std::atan2(X.linear()(1, 0), X.linear()(0, 0));
  };

  bool closed = false;
  try {
    // 0. A hand left low (a goal cut short) goes straight up first.
    if (tip_z_now() < approach_tip_z - 1e-4) {
      const Vector3 at = hand.tool_pose().translation();
      move(robot::tool_pose_pointing_down(Vector3(at.x(), at.y(), approach_tip_z + p.gripper.finger_length), yaw_now()),
           p.slow_speed, "lifting clear before the approach");
    }
    // 1-2. Over the handle, open, and down in guarded steps.
    move(tool_at(0.0, approach_tip_z), p.fast_speed, "moving over the handle");
    ++result.motions;
    if (hand.set_gripper(p.open_width, false, p.gripper_speed) == MotionOutcome::kRejected) {
      result.message = "the gripper cannot open to " + mm(p.open_width);
      throw Failed{};
    }
    double tip_z = approach_tip_z;
    while (tip_z > grasp_tip_z + 1e-9) {
      const auto r = hand.finger_samples(samples);
      if (any_contact(r)) {
        result.message = "contact while lowering beside the handle";
        throw Failed{};
      }
      for (int tip : {robot::kLeftTip, robot::kRightTip}) {
        const auto d = mean_reading(r, tip);
        if (d && *d < tip_z - grasp_tip_z - p.obstacle_margin) {
          result.message = std::string(tip == robot::kLeftTip ? "left" : "right") + " fingertip sees a surface " +
                           mm(*d) + " below it, above the grasp height: the handle (or the body) is under the finger";
          throw Failed{};
        }
      }
      tip_z = std::max(grasp_tip_z, tip_z - p.descend_step);
      move(tool_at(0.0, tip_z), p.slow_speed, "lowering beside the handle");
    }
    // 3. Re-aim at the handle: its middle (at the sensors' radius) is half the difference of
    //    the two sides' readings along the closing axis from the fingers' centre; the grasp
    //    turns about the cup's axis to put the fingers' centre there. The closing axis is then
    //    square to the handle within the handle's own offset from the radius (2.5 deg for the
    //    mug) rather than find_handle's bearing error (up to 10 deg), so both pads press flat.
    for (int k = 0; k < 3; ++k) {
      const auto r = hand.finger_samples(samples);
      const auto x_left = side_reading(r, p.left_sensors), x_right = side_reading(r, p.right_sensors);
      if (!x_left || !x_right) break;  // the handle is not seen from both sides: close as we are
      const double along = std::clamp(0.5 * (*x_left - *x_right), -p.max_centring_shift, p.max_centring_shift);
      const double delta = std::atan2(along, reach);
      if (std::abs(along) < 0.0005) break;
      bearing += delta;
      move(tool_at(0.0, grasp_tip_z), p.slow_speed, "centring on the handle");
    }
    // 4. Close until both pads press, and check what they hold.
    closed = true;
    result.X_BaseTool_grasp = hand.tool_pose();
    ++result.motions;
    hand.set_gripper(p.gripper.min_width, false, p.gripper_speed);
    const auto held = hand.finger_samples(samples);
    const double width = held.back().gripper_width;
    const bool left = pad_contact(held, robot::Finger::kLeft), right = pad_contact(held, robot::Finger::kRight);
    if (width <= p.min_grasp_width) {
      result.message = "closed on nothing: the gripper closed to " + mm(width) + " with no handle between the pads";
      throw Failed{};
    }
    if (left != right) {
      result.message = std::string("one finger only: the ") + (left ? "left" : "right") + " pad touches, the " +
                       (left ? "right" : "left") + " does not (the gripper stopped at " + mm(width) + ")";
      throw Failed{};
    }
    if (!left) {
      result.message = "the gripper stopped at " + mm(width) + " but neither pad's sensors report contact";
      throw Failed{};
    }
    result.grasped = true;
    result.grasp_width = width;
    for (int i = 0; i < robot::kSensorCount; ++i) {
      if (!robot::is_tip(i) && held.back().contact[i]) result.contact_points.push_back(held.back().S[i].translation());
    }

    // 5. Lift, turn about the axis in steps, lower, release, lift clear.
    const double lifted_tip_z = grasp_tip_z + lift;
    move(tool_at(0.0, lifted_tip_z), p.slow_speed, "lifting the cup");
    const int steps = std::max(1, static_cast<int>(std::ceil(std::abs(turn) / p.turn_step - 1e-9)));
    for (int k = 1; k <= steps; ++k) {
      const double angle = k == steps ? turn : turn * k / steps;
      hand.report("grasp_and_turn", k);
      move(tool_at(angle, lifted_tip_z), p.slow_speed, "turning the cup (" + deg(result.turned) + " turned)");
      result.turned = angle;
    }
    move(tool_at(turn, grasp_tip_z + p.set_down_clearance), p.slow_speed, "setting the cup down");
    ++result.motions;
    hand.set_gripper(p.open_width, false, p.gripper_speed);
    closed = false;
    result.released = true;
    move(tool_at(turn, approach_tip_z), p.slow_speed, "lifting clear of the cup");
    result.message = "grasped the handle (" + mm(result.grasp_width) + " between the pads), turned " +
                     deg(result.turned) + ", set it down";
  } catch (const Failed&) {
    // Open (a held cup is set down where it is) and lift straight up, clear of the cup.
    if (closed) {
      ++result.motions;
      hand.set_gripper(p.open_width, false, p.gripper_speed);
      result.released = result.grasped;
    }
    if (tip_z_now() < approach_tip_z - 1e-4) {
      const Vector3 at = hand.tool_pose().translation();
      ++result.motions;
      hand.move_to(
          robot::tool_pose_pointing_down(Vector3(at.x(), at.y(), approach_tip_z + p.gripper.finger_length), yaw_now()),
          p.slow_speed);
    }
  }
  return result;
}

GraspParameters grasp_parameters(const pb::ExplorationConfig& config) {
  const auto& c = config.grasp();
  GraspParameters p;
  p.open_width = c.open_width();
  p.min_grasp_width = c.min_grasp_width();
  p.handle_depth = c.handle_depth();
  p.body_radius = c.body_radius();
  p.body_clearance = c.body_clearance();
  p.tip_below_estimate = c.tip_below_estimate();
  p.cup_height = c.cup_height();
  p.approach_clearance = c.approach_clearance();
  p.descend_step = c.descend_step();
  p.obstacle_margin = c.obstacle_margin();
  p.turn_step = c.turn_step();
  p.fast_speed = c.fast_speed();
  p.slow_speed = c.slow_speed();
  p.gripper_speed = c.gripper_speed();
  p.lift = c.lift();
  p.set_down_clearance = c.set_down_clearance();
  p.max_centring_shift = c.max_centring_shift();
  p.min_axis_distance = c.min_axis_distance();
  p.max_axis_distance = c.max_axis_distance();
  if (c.left_sensors_size() == 4) std::copy(c.left_sensors().begin(), c.left_sensors().end(), p.left_sensors.begin());
  if (c.right_sensors_size() == 4) {
    std::copy(c.right_sensors().begin(), c.right_sensors().end(), p.right_sensors.begin());
  }
  for (int i : p.left_sensors) {
    if (i < 0 || i > 6) throw std::invalid_argument("grasp.left_sensors: inner left sensors are 0..6");
  }
  for (int i : p.right_sensors) {
    if (i < 8 || i > 14) throw std::invalid_argument("grasp.right_sensors: inner right sensors are 8..14");
  }
  p.samples_per_step = static_cast<int>(c.samples_per_step());
  p.gripper = robot::from_proto(config.gripper());
  return p;
}

std::string GraspAndTurnBehaviour::check(const BehaviourRequest& request) const {
  if (p_.open_width > p_.gripper.max_width + 1e-9) return "grasp.open_width is wider than the gripper opens";
  if (!request.estimate.allFinite() || request.estimate.head<2>().norm() <= 0.0) {
    return "no handle point (estimate: find_handle's points[\"handle\"])";
  }
  for (const char* name : {"axis_x", "axis_y", "turn"}) {
    if (!request.parameters.count(name)) return std::string("parameter '") + name + "' is missing";
    if (!std::isfinite(request.parameters.at(name))) return std::string("parameter '") + name + "' is not finite";
  }
  const double turn = request.parameters.at("turn");
  if (std::abs(turn) > 2 * M_PI + 1e-9) return "turn " + deg(turn) + " is more than a whole turn";
  const double lift = request.parameter("lift", p_.lift);
  if (!std::isfinite(lift) || lift < 0.0 || lift > 0.2) return "lift must be in [0, 0.2] m";
  const Eigen::Vector2d axis(request.parameters.at("axis_x"), request.parameters.at("axis_y"));
  const double distance = (request.estimate.head<2>() - axis).norm();
  if (distance < p_.min_axis_distance || distance > p_.max_axis_distance) {
    return "the handle point is " + mm(distance) + " from the cup's axis (a handle is " + mm(p_.min_axis_distance) +
           " to " + mm(p_.max_axis_distance) + " from it)";
  }
  return "";
}

BehaviourOutcome GraspAndTurnBehaviour::run(Hand& hand, const BehaviourRequest& request) const {
  const double turn = request.parameters.at("turn");
  const Eigen::Vector2d axis(request.parameters.at("axis_x"), request.parameters.at("axis_y"));
  const GraspAndTurnResult r =
      grasp_and_turn(hand, request.estimate, axis, turn, request.parameter("lift", p_.lift), p_);
  BehaviourOutcome out;
  out.succeeded = r.grasped && r.released && std::abs(r.turned - turn) < 1e-9;
  out.message = r.message;
  out.attempts = 1;
  out.motions = r.motions;
  out.values["grasped"] = r.grasped ? 1.0 : 0.0;
  out.values["turned"] = r.turned;
  out.values["grasp_width"] = r.grasp_width;
  if (r.grasped) out.points["grasp"] = r.X_BaseTool_grasp.translation();
  out.contact_points = r.contact_points;
  return out;
}

}  // namespace proxfusion::exploration
