#include "proxfusion/exploration/find_object_centroid.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "exploration.pb.h"

namespace proxfusion::exploration {

namespace {

constexpr int kLeftInner = 6;    // inner sensor of the left finger nearest the tip
constexpr int kRightInner = 14;  // its partner on the right finger

// A failed step of the behaviour (not an exception to the caller: it becomes a result).
struct Failure {
  std::string why;
  // Where the cube probably is, relative to the hand (object frame), when the failure says so
  // (a false bottom: the cube is under one finger); the next attempt starts there.
  bool has_shift = false;
  double shift_u = 0.0, shift_v = 0.0;
};

// Guarded motions in the object's frame F: origin at the estimate, axes turned by `yaw`;
// (u, v) in the table plane, z the fingertip height in base.
class Mover {
 public:
  Mover(Hand& hand, const Vector3& origin, const CentroidParameters& p, CentroidResult* result)
      : hand_(hand), origin_(origin), p_(p), result_(result), R_(rotation_z(p.yaw)) {}

  Vector3 to_base(double u, double v, double tip_z) const {
    const Vector3 planar = origin_ + R_ * Vector3(u, v, 0.0);
    return Vector3(planar.x(), planar.y(), tip_z + p_.gripper.finger_length);
  }
  Vector3 to_frame(const Vector3& p_base) const {
    const Vector3 local = R_.transpose() * (p_base - Vector3(origin_.x(), origin_.y(), 0.0));
    return Vector3(local.x(), local.y(), p_base.z());
  }

  void go(double u, double v, double tip_z, double speed) {
    if (++result_->guarded_steps > p_.max_steps)
      throw Failure{"gave up after " + std::to_string(p_.max_steps) + " motions"};
    const MotionOutcome outcome = hand_.move_to(robot::tool_pose_pointing_down(to_base(u, v, tip_z), p_.yaw), speed);
    if (outcome == MotionOutcome::kCollision) throw Failure{"the arm reported a collision"};
    if (outcome == MotionOutcome::kRejected) throw Failure{"the arm rejected a motion (outside its workspace?)"};
    if (outcome == MotionOutcome::kPreempted) throw Failure{"a motion was preempted by another command"};
    u_ = u;
    v_ = v;
    tip_z_ = tip_z;
  }
  void gripper(double width, bool stop_on_contact, double speed, MotionOutcome* outcome = nullptr) {
    const MotionOutcome o = hand_.set_gripper(width, stop_on_contact, speed);
    if (o == MotionOutcome::kRejected) throw Failure{"the gripper rejected width " + std::to_string(width)};
    if (outcome) *outcome = o;
  }

  double u() const { return u_; }
  double v() const { return v_; }
  double tip_z() const { return tip_z_; }

 private:
  Hand& hand_;
  Vector3 origin_;
  const CentroidParameters& p_;
  CentroidResult* result_;
  Eigen::Matrix3d R_;
  double u_ = 0, v_ = 0, tip_z_ = 0;
};

// Whether an inner reading sees the cube (not merely the other finger's pad at the far side).
bool sees_cube(const FingerReading& r, int sensor, double limit) { return r.valid[sensor] && r.x[sensor] < limit; }

// Height (base z) of what the tips see, or nothing.
std::optional<double> tip_surface(const FingerReading& r, int tip) {
  if (!r.valid[tip]) return std::nullopt;
  return r.point(tip).z();
}

// A cube under one of the fingers (one tip sees a surface well above the other, or above the
// table): the hand must move so the cube comes between the pads instead.
void check_under_fingers(const FingerReading& r, std::optional<double> table, double hazard, double shift,
                         double v_here) {
  const auto left = tip_surface(r, robot::kLeftTip), right = tip_surface(r, robot::kRightTip);
  const bool left_high = left && ((right && *left - *right > hazard) || (table && *left - *table > hazard));
  const bool right_high = right && ((left && *right - *left > hazard) || (table && *right - *table > hazard));
  if (left_high || right_high) {
    Failure f{std::string("false bottom: something under the ") + (left_high ? "left" : "right") + " finger"};
    f.has_shift = true;
    f.shift_u = left_high ? -shift : shift;
    f.shift_v = v_here;
    throw f;
  }
}

// 0. Down until the tips see the table within `clearance`, checking that nothing is under a
//    finger; returns the table height as proximity sees it.
double hover(Hand& hand, Mover& m, const CentroidParameters& p, double clearance, double floor_z, double hazard,
             double shift) {
  for (;;) {
    const FingerReading r = hand.fingers();
    check_under_fingers(r, std::nullopt, hazard, shift, m.v());
    const auto left = tip_surface(r, robot::kLeftTip), right = tip_surface(r, robot::kRightTip);
    double step = p.coarse_step * 2;
    if (left || right) {
      const double x = std::min(left ? r.x[robot::kLeftTip] : 1.0, right ? r.x[robot::kRightTip] : 1.0);
      if (x <= clearance) return left && right ? 0.5 * (*left + *right) : (left ? *left : *right);
      step = std::clamp(0.6 * (x - clearance), p.fine_step, 2 * p.coarse_step);
    }
    if (m.tip_z() - step < floor_z)
      throw Failure{"no table under the fingers down to " + std::to_string(floor_z) + " m"};
    m.go(m.u(), m.v(), m.tip_z() - step, p.slow_speed * 2);
  }
}

// 0b. At hover height, along the path the Y sweep will take: the tips see a cube that would be
//     under a finger down there (and in the way of the sweep) before the fingers go down.
void hazard_sweep(Hand& hand, Mover& m, const CentroidParameters& p, double table, double hazard, double shift) {
  const double half = p.search_radius + p.sweep_margin;
  const double u = m.u();
  for (double v = -half; v <= half + 1e-9; v += p.coarse_step) {
    m.go(u, v, m.tip_z(), p.slow_speed * 2);
    check_under_fingers(hand.fingers(), table, hazard, shift, v);
  }
  m.go(u, 0.0, m.tip_z(), p.slow_speed * 2);
}

// 1. Descend until the tips see the table at eps_table, then touch it. Returns the table height
//    (base z of the fingertip pads at contact).
double descend(Hand& hand, Mover& m, const CentroidParameters& p, double floor_z) {
  for (;;) {
    const FingerReading r = hand.fingers();
    const bool left = r.valid[robot::kLeftTip], right = r.valid[robot::kRightTip];
    double step = p.coarse_step * 2;
    double speed = p.fast_speed;
    if (left || right) {
      const double z_left = r.point(robot::kLeftTip).z(), z_right = r.point(robot::kRightTip).z();
      // Both tips should see the same table; one much higher sees the top of something: a false
      // bottom. The cube is under a finger, so this estimate is no good.
      if (left && right && std::abs(z_left - z_right) > 0.012) {
        throw Failure{"false bottom: the tips see surfaces " + std::to_string(std::abs(z_left - z_right)) + " m apart"};
      }
      const double x = left && right ? std::min(r.x[robot::kLeftTip], r.x[robot::kRightTip])
                                     : (left ? r.x[robot::kLeftTip] : r.x[robot::kRightTip]);
      if (x <= p.eps_table + 0.001) break;
      step = std::clamp(0.6 * (x - p.eps_table), p.fine_step, 2 * p.coarse_step);
      speed = p.slow_speed * 2;
    }
    if (m.tip_z() - step < floor_z)
      throw Failure{"no table under the fingers down to " + std::to_string(floor_z) + " m"};
    m.go(m.u(), m.v(), m.tip_z() - step, speed);
  }
  // Proximity put the tips eps_table above the table, but Equation 1 reads long or short with
  // the table's reflectivity; contact does not. Touch the table with the tips for its height,
  // then lift back to eps_table.
  const double hover = m.tip_z();
  for (double travelled = 0.0; travelled < 2.0 * p.eps_table + 0.005; travelled += p.fine_step) {
    const FingerReading r = hand.fingers();
    if (r.contact[robot::kLeftTip] || r.contact[robot::kRightTip]) {
      const double table = m.tip_z();
      m.go(m.u(), m.v(), table + p.eps_table, p.slow_speed);
      return table;
    }
    m.go(m.u(), m.v(), m.tip_z() - p.fine_step, p.slow_speed);
  }
  throw Failure{"the tips did not touch the table within " + std::to_string(2.0 * p.eps_table + 0.005) +
                " m below where proximity placed it (hovered at " + std::to_string(hover) + ")"};
}

// 2. Sweep along v until sensors 6/14 see the cube between the fingers; returns the middle of the
//    stretch over which they see it.
std::optional<double> find_line(Hand& hand, Mover& m, const CentroidParameters& p, double see_limit) {
  const double half = p.search_radius + p.sweep_margin;
  const double u = m.u();
  std::optional<double> first_seen, last_seen;
  // From the middle out, alternating sides, so a good estimate is confirmed at once.
  std::vector<double> order;
  for (double v = 0.0; v <= half + 1e-9; v += p.coarse_step) {
    order.push_back(v);
    if (v > 0) order.push_back(-v);
  }
  for (double v : order) {
    m.go(u, v, m.tip_z(), p.slow_speed * 2);
    const FingerReading r = hand.fingers();
    if (sees_cube(r, kLeftInner, see_limit) || sees_cube(r, kRightInner, see_limit)) {
      first_seen = v;
      break;
    }
  }
  if (!first_seen) return std::nullopt;
  // Walk both ways from where it was first seen to where it is lost.
  double lo = *first_seen, hi = *first_seen;
  for (double v = *first_seen + p.coarse_step; v <= half + 0.03; v += p.coarse_step) {
    m.go(u, v, m.tip_z(), p.slow_speed * 2);
    const FingerReading r = hand.fingers();
    if (!(sees_cube(r, kLeftInner, see_limit) || sees_cube(r, kRightInner, see_limit))) break;
    hi = v;
  }
  for (double v = *first_seen - p.coarse_step; v >= -half - 0.03; v -= p.coarse_step) {
    m.go(u, v, m.tip_z(), p.slow_speed * 2);
    const FingerReading r = hand.fingers();
    if (!(sees_cube(r, kLeftInner, see_limit) || sees_cube(r, kRightInner, see_limit))) break;
    lo = v;
  }
  last_seen = hi;
  return 0.5 * (lo + *last_seen);
}

// 3. Along +u until sensor 6 reports contact, slowing as x6 falls. Returns false at the bounded
//    search distance (the paper's timeout).
bool approach_contact(Hand& hand, Mover& m, const CentroidParameters& p, double max_travel) {
  const double start = m.u();
  for (;;) {
    const FingerReading r = hand.fingers();
    if (r.contact[kLeftInner]) return true;
    double step = p.coarse_step;
    double speed = p.slow_speed * 2;
    if (r.valid[kLeftInner]) {
      // Proximity says how far the face is (Equation 1 reads a few mm long on darker surfaces, so
      // the last steps are small enough that contact is caught before the pad pushes).
      step = std::clamp(0.4 * (r.x[kLeftInner] - 0.003), p.fine_step, p.coarse_step);
      speed = p.slow_speed;
    }
    if (m.u() + step - start > max_travel) return false;
    m.go(m.u() + step, m.v(), m.tip_z(), speed);
  }
}

}  // namespace

CentroidResult find_object_centroid(Hand& hand, const Vector3& estimate, double size, const CentroidParameters& p) {
  CentroidResult result;
  const double half_free = 0.5 * (p.open_width - size);  // pad to cube face when centred
  // Starting points of successive attempts, in the object frame: the estimate, then shifted
  // along u and v by the search radius.
  // Starting points of successive attempts, in the object frame: the estimate; then where a
  // false bottom says the cube is; otherwise shifted along u (the cube beyond the pads) and along
  // v (beyond the sweep) by the search radius.
  std::vector<std::pair<double, double>> fallbacks = {
      {-p.search_radius, 0.0}, {p.search_radius, 0.0}, {0.0, 2.0 * p.search_radius}, {0.0, -2.0 * p.search_radius}};
  std::pair<double, double> start = {0.0, 0.0};
  const double finger_offset =
      0.5 * p.open_width + 0.5 * p.gripper.finger_thickness;  // tip sensor from the hand centre
  const double hazard = 0.5 * size;  // a surface this far above the table is something standing on it
  std::string last_failure = "not attempted";
  {
    // The hand may be anywhere: a goal cut short (a crashed exploration, a cancel) can leave the
    // fingers down beside a cube. Straight up first, so that the move over the estimate does not
    // sweep through what stands on the table.
    Isometry3 up = hand.tool_pose();
    const double clear_tool_z = estimate.z() + 0.5 * size + p.approach_height + 0.03 + p.gripper.finger_length;
    if (up.translation().z() < clear_tool_z - 0.001) {
      hand.report("lift", 0);
      up.translation().z() = clear_tool_z;
      const MotionOutcome outcome = hand.move_to(up, p.slow_speed * 2);
      if (outcome != MotionOutcome::kReached) {
        result.message = "could not lift the hand clear of the table first";
        return result;
      }
    }
  }
  for (int attempt = 0; attempt < p.max_attempts; ++attempt) {
    result.attempts = attempt + 1;
    Mover m(hand, estimate + rotation_z(p.yaw) * Vector3(start.first, start.second, 0.0), p, &result);
    try {
      hand.report("approach", result.attempts);
      const double start_tip = estimate.z() + 0.5 * size + p.approach_height;
      m.go(0.0, 0.0, start_tip + 0.03, p.fast_speed);  // above, before the fingers open wide
      m.gripper(p.open_width, false, 0.05);
      m.go(0.0, 0.0, start_tip, p.fast_speed);

      hand.report("hover", result.attempts);
      const double floor_z = estimate.z() - 0.5 * size - 0.04;
      const double table_seen = hover(hand, m, p, size + 0.006, floor_z, hazard, finger_offset);
      hazard_sweep(hand, m, p, table_seen, hazard, finger_offset);

      hand.report("descend", result.attempts);
      const double table = descend(hand, m, p, floor_z);
      result.table_height = table;

      hand.report("find_line", result.attempts);
      const double see_limit = p.open_width - size + 0.01;  // farther is the other finger's pad
      const auto line = find_line(hand, m, p, see_limit);
      if (!line) throw Failure{"the inner sensors never saw the cube between the fingers"};
      m.go(m.u(), *line, m.tip_z(), p.slow_speed * 2);

      hand.report("approach_x", result.attempts);
      // From u = 0 the cube lies between the pads wherever it is within the search radius, so the
      // left pad can close in on it without the right one passing over it.
      if (!approach_contact(hand, m, p, 2.0 * half_free + 0.01)) {
        throw Failure{"no contact on sensor 6 within the search distance"};
      }

      hand.report("center", result.attempts);
      // The left pad touches the -u face; the centre is half the free space back.
      m.go(m.u() - half_free, m.v(), m.tip_z(), p.slow_speed);
      double u_centre = 0.0;
      for (int k = 0;; ++k) {
        // A few samples at each position: at ~4 cm a reading's noise is a few tenths of a mm.
        const std::vector<FingerReading> samples = hand.finger_samples(4);
        double x6 = 0, x14 = 0, mid = 0;
        for (const auto& r : samples) {
          if (!r.valid[kLeftInner] || !r.valid[kRightInner]) throw Failure{"lost sight of the cube while centring"};
          x6 += r.x[kLeftInner];
          x14 += r.x[kRightInner];
          mid += 0.5 * (m.to_frame(r.point(kLeftInner)).x() + m.to_frame(r.point(kRightInner)).x());
        }
        const double n = static_cast<double>(samples.size());
        const double error = (x6 - x14) / n;
        // Both sensors see the cube's faces from the same distance: whatever Equation 1 makes of
        // the surface's reflectivity, it makes of both, and the middle of the two points is right.
        u_centre = mid / n;
        if (std::abs(error) <= p.centre_tolerance || k >= 6) break;
        m.go(m.u() + 0.5 * error, m.v(), m.tip_z(), p.slow_speed);
      }

      hand.report("grasp_x", result.attempts);
      // Close on the cube (the paper's P0, P1: where the pads touch its X faces).
      MotionOutcome closed;
      m.gripper(p.gripper.min_width, true, 0.01, &closed);
      if (closed != MotionOutcome::kContact) throw Failure{"the gripper closed on nothing"};
      const FingerReading grasp = hand.fingers();
      const Vector3 P0 = grasp.valid[kLeftInner] ? grasp.point(kLeftInner) : grasp.S[kLeftInner].translation();
      const Vector3 P1 = grasp.valid[kRightInner] ? grasp.point(kRightInner) : grasp.S[kRightInner].translation();
      // The centre along u from the grasp, not from the balance at 4 cm: there both sensors are
      // far down Equation 1's curve, where a base value that drifted, or a sensor that reads a
      // little long, moves its distance by millimetres (measured under the reality gap's drift:
      // up to 6 mm by the end of a seed). Closed, one pad touches its face and the other sensor
      // sees the opposite face from a millimetre or two, where the signal is about a hundred
      // times stronger (b = 0.3 per cm over ~3.8 cm) and the same errors about a hundredth. A
      // sensor without a valid reading has its pad's position stand in (above); a grasp midpoint
      // more than the free space's half from the balance is not believed, and the balance's
      // centre stays.
      const double u_grasp = 0.5 * (m.to_frame(P0).x() + m.to_frame(P1).x());
      if (std::abs(u_grasp - u_centre) < half_free) u_centre = u_grasp;

      hand.report("edges_y", result.attempts);
      m.gripper(size + 2.0 * p.edge_gap, false, 0.02);
      m.go(u_centre, m.v(), m.tip_z(), p.slow_speed);
      const auto clear = [&](const FingerReading& reading) {
        return !sees_cube(reading, kLeftInner, p.eps_cube) && !sees_cube(reading, kRightInner, p.eps_cube);
      };
      // Along v until both sensors are clear of the cube: coarse steps, then one back and fine.
      const double coarse_edge_step = 8.0 * p.edge_step;
      const auto find_edge = [&](double direction) {
        for (int k = 0; k < 100 && !clear(hand.fingers()); ++k)
          m.go(m.u(), m.v() + direction * coarse_edge_step, m.tip_z(), p.slow_speed);
        m.go(m.u(), m.v() - direction * coarse_edge_step, m.tip_z(), p.slow_speed);
        for (int k = 0; k < 100 && !clear(hand.fingers()); ++k)
          m.go(m.u(), m.v() + direction * p.edge_step, m.tip_z(), p.slow_speed);
        const FingerReading at = hand.fingers();
        // A Vector3, not the Eigen expression make_pair would deduce: that would refer to `at`,
        // gone when the lambda returns.
        return std::make_pair(m.v() - direction * 0.5 * p.edge_step,
                              Vector3(0.5 * (at.S[kLeftInner].translation() + at.S[kRightInner].translation())));
      };
      const auto [v_plus, P2] = find_edge(+1.0);
      m.go(m.u(), v_plus - size, m.tip_z(), p.slow_speed);  // back across the cube
      const auto [v_minus, P3] = find_edge(-1.0);
      const double v_centre = 0.5 * (v_plus + v_minus);

      // Leave the cube as it was: open, lift.
      m.gripper(p.open_width, false, 0.05);
      m.go(m.u(), m.v(), start_tip, p.slow_speed * 2);

      const Vector3 planar = m.to_base(u_centre, v_centre, 0.0);
      result.centroid = Vector3(planar.x(), planar.y(), table + 0.5 * size);
      result.contact_points = {P0, P1, P2, P3};
      result.found = true;
      result.message = "found";
      return result;
    } catch (const Failure& failure) {
      last_failure = failure.why;
      hand.report("retry: " + failure.why, result.attempts);
      if (failure.has_shift) {
        start = {start.first + failure.shift_u, start.second + failure.shift_v};
      } else if (!fallbacks.empty()) {
        start = fallbacks.front();
        fallbacks.erase(fallbacks.begin());
      }
      // Back out upwards before the next attempt (a failed move leaves the arm where it stopped).
      try {
        hand.set_gripper(p.open_width, false, 0.05);
        const Isometry3 now = hand.tool_pose();
        Vector3 up = now.translation();
        up.z() = std::max(up.z(), estimate.z() + 0.5 * size + p.approach_height + 0.03 + p.gripper.finger_length);
        hand.move_to(robot::tool_pose_pointing_down(up, p.yaw), p.slow_speed * 2);
      } catch (const BehaviourStopped&) {
        throw;
      }
    }
  }
  result.found = false;
  result.message = last_failure;
  return result;
}

CentroidParameters centroid_parameters(const pb::ExplorationConfig& config) {
  const auto& c = config.centroid_search();
  CentroidParameters p;
  p.open_width = c.open_width();
  p.search_radius = c.search_radius();
  p.eps_table = c.eps_table();
  p.eps_cube = c.eps_cube();
  p.approach_height = c.approach_height();
  p.fast_speed = c.fast_speed();
  p.slow_speed = c.slow_speed();
  p.coarse_step = c.coarse_step();
  p.fine_step = c.fine_step();
  p.edge_gap = c.edge_gap();
  p.edge_step = c.edge_step();
  p.centre_tolerance = c.centre_tolerance();
  p.max_attempts = static_cast<int>(c.max_attempts());
  p.sweep_margin = c.sweep_margin();
  p.max_steps = static_cast<int>(c.max_steps());
  p.gripper = robot::from_proto(config.gripper());
  return p;
}

std::string FindObjectCentroidBehaviour::check(const BehaviourRequest& request) const {
  if (!(request.object_size > 0.0 && request.object_size < 0.2)) return "object size must be in (0, 0.2) m";
  if (request.search_radius > 0.1) return "search radius must be at most 0.1 m";
  return "";
}

BehaviourOutcome FindObjectCentroidBehaviour::run(Hand& hand, const BehaviourRequest& request) const {
  CentroidParameters p = parameters_;
  if (request.search_radius > 0) p.search_radius = request.search_radius;
  p.yaw = request.parameter("yaw", p.yaw);
  const CentroidResult r = find_object_centroid(hand, request.estimate, request.object_size, p);
  BehaviourOutcome out;
  out.succeeded = r.found;
  out.message = r.message;
  out.attempts = r.attempts;
  out.motions = r.guarded_steps;
  if (r.found) out.points["centroid"] = r.centroid;
  out.values["table_height"] = r.table_height;
  out.contact_points = r.contact_points;
  return out;
}

}  // namespace proxfusion::exploration
