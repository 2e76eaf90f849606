// Algorithm 2 on a hand around an ideal cup (a cylinder with a box for a handle, proximity by ray
// casting: the geometry alone, no sensor model), then on the simulator's YCB mug.
#include "proxfusion/exploration/handle_search.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "exploration.pb.h"
#include "sim_hand.h"

namespace proxfusion::exploration {
namespace {

constexpr double kRange = 0.05;  // m, the sensors' reach

double angle_between(double a, double b) { return std::abs(std::remainder(a - b, 2 * M_PI)); }

// A cup on a table at z = 0 shaped like the YCB mug: body radius 4.4 cm, 8.1 cm tall; the handle
// a box from the body out to 6.7 cm, 1.3 cm thick, 2 to 7 cm high, at `bearing` (none: absent).
struct IdealCup {
  Vector3 axis{0.58, 0.02, 0.0};
  double radius = 0.044, height = 0.081;
  std::optional<double> bearing = 0.7;
  double handle_outer = 0.067, handle_half_thickness = 0.0065, handle_low = 0.02, handle_high = 0.07;

  Vector3 handle_centre() const {
    const double r = 0.5 * (radius + handle_outer);
    return axis + Vector3(r * std::cos(*bearing), r * std::sin(*bearing), 0.5 * (handle_low + handle_high));
  }
  double distance_to_surface(const Vector3& p) const {
    const double body = std::abs((p - axis).head<2>().norm() - radius);
    return p.z() >= 0.0 && p.z() <= height ? body : 1.0;
  }

  // Nearest hit along the ray (origin o, unit direction d) within the sensors' reach.
  std::optional<double> cast(const Vector3& o, const Vector3& d) const {
    std::optional<double> best;
    const auto take = [&](double t) {
      if (t >= 0.0 && t <= kRange && (!best || t < *best)) best = t;
    };
    // Body: |(o + t d - axis)_xy| = radius, within the height.
    const Eigen::Vector2d q = (o - axis).head<2>(), v = d.head<2>();
    const double a = v.squaredNorm(), b = 2 * q.dot(v), c = q.squaredNorm() - radius * radius;
    if (a > 1e-12 && b * b - 4 * a * c >= 0) {
      for (double sign : {-1.0, 1.0}) {
        const double t = (-b + sign * std::sqrt(b * b - 4 * a * c)) / (2 * a);
        const double z = o.z() + t * d.z();
        if (z >= 0 && z <= height) take(t);
      }
    }
    // Table.
    if (d.z() < -1e-9) take(-o.z() / d.z());
    // Handle: a box in its own frame (x out from the axis, y across, z up).
    if (bearing) {
      const Eigen::Matrix3d R = Eigen::AngleAxisd(*bearing, Vector3::UnitZ()).toRotationMatrix();
      const Vector3 lo(radius - 0.002, -handle_half_thickness, handle_low),
          hi(handle_outer, handle_half_thickness, handle_high);
      const Vector3 ol = R.transpose() * (o - axis), dl = R.transpose() * d;
      double t0 = 0.0, t1 = kRange;
      bool hit = true;
      for (int k = 0; k < 3 && hit; ++k) {
        if (std::abs(dl[k]) < 1e-12) {
          hit = ol[k] >= lo[k] && ol[k] <= hi[k];
          continue;
        }
        double ta = (lo[k] - ol[k]) / dl[k], tb = (hi[k] - ol[k]) / dl[k];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        hit = t0 <= t1;
      }
      if (hit) take(t0);
    }
    return best;
  }
};

// A perfect arm and perfect sensors around the ideal cup; contact when a sensor's ray starts
// inside or touching a surface.
class CupHand : public Hand {
 public:
  explicit CupHand(const IdealCup& cup) : cup_(cup) {}
  MotionOutcome move_to(const Isometry3& X, double) override {
    if (stop_after_ && ++moves_ > *stop_after_) throw BehaviourStopped(BehaviourStopped::Why::kCancelled, "cancelled");
    X_ = X;
    return MotionOutcome::kReached;
  }
  MotionOutcome guarded_move_to(const Isometry3& X, double speed) override { return move_to(X, speed); }
  MotionOutcome set_gripper(double width, bool, double) override {
    width_ = width;
    return MotionOutcome::kReached;
  }
  FingerReading fingers() override {
    FingerReading r;
    const auto S = robot::sensor_poses(geometry_, X_, width_);
    for (int i = 0; i < robot::kSensorCount; ++i) {
      const auto t = cup_.cast(S[i].translation(), S[i].linear().col(2));
      r.S[i] = S[i];
      r.valid[i] = t.has_value();
      r.x[i] = t.value_or(0.0);
      r.contact[i] = t && *t < 0.0005;
    }
    r.gripper_width = width_;
    r.stamp = ++stamp_;
    return r;
  }
  std::vector<FingerReading> finger_samples(int count) override { return std::vector<FingerReading>(count, fingers()); }
  Isometry3 tool_pose() override { return X_; }
  void report(const std::string&, int) override {}

  const robot::GripperGeometry& geometry() const { return geometry_; }
  std::optional<int> stop_after_;

 private:
  IdealCup cup_;
  robot::GripperGeometry geometry_;
  Isometry3 X_ = robot::tool_pose_pointing_down(Vector3(0.3, 0.4, 0.3), 0.0);
  double width_ = 0.1;
  int moves_ = 0;
  StampNs stamp_ = 0;
};

HandleSearchParameters parameters(const CupHand& hand) {
  HandleSearchParameters p = handle_search_parameters(pb::ExplorationConfig());
  p.gripper = hand.geometry();
  return p;
}

Vector3 vision_estimate(const IdealCup& cup) { return cup.axis + Vector3(0.006, -0.005, 0.04); }

TEST(FindHandle, FindsAHandleOnTheLeftFingersSide) {
  IdealCup cup;
  cup.bearing = 0.7;  // reached by the left finger (it starts on the -x side) after about 40 deg
  CupHand hand(cup);
  const auto r = find_handle(hand, vision_estimate(cup), parameters(hand), true);
  ASSERT_TRUE(r.found) << r.message;
  EXPECT_LT(angle_between(r.bearing, *cup.bearing), 10.0 * M_PI / 180) << r.bearing;
  EXPECT_LT((r.handle_point - cup.handle_centre()).head<2>().norm(), 0.02);
  EXPECT_NEAR(r.table_height, 0.0, 0.001);
  EXPECT_LT((r.axis - cup.axis).head<2>().norm(), 0.002) << "the axis from the body, not the estimate";
  EXPECT_LE(r.found_at, M_PI);
  EXPECT_EQ(r.contacts, 0);
}

TEST(FindHandle, FindsAHandleOnTheRightFingersSide) {
  IdealCup cup;
  cup.bearing = 0.7 + M_PI;
  CupHand hand(cup);
  const auto r = find_handle(hand, vision_estimate(cup), parameters(hand), true);
  ASSERT_TRUE(r.found) << r.message;
  EXPECT_LT(angle_between(r.bearing, *cup.bearing), 10.0 * M_PI / 180) << r.bearing;
  EXPECT_LT((r.handle_point - cup.handle_centre()).head<2>().norm(), 0.02);
}

TEST(FindHandle, EveryBearingIsFoundWithinHalfAStep) {
  for (int degrees = -180; degrees < 180; degrees += 7) {
    IdealCup cup;
    cup.bearing = degrees * M_PI / 180;
    CupHand hand(cup);
    const auto r = find_handle(hand, vision_estimate(cup), parameters(hand), true);
    ASSERT_TRUE(r.found) << degrees << " deg: " << r.message;
    EXPECT_LT(angle_between(r.bearing, *cup.bearing), 12.0 * M_PI / 180) << degrees << " deg, found " << r.bearing;
  }
}

TEST(FindHandle, ACupWithoutAHandleIsNotFoundAfterTheWholeTurnAndTheHandLiftsClear) {
  IdealCup cup;
  cup.bearing.reset();
  CupHand hand(cup);
  const auto p = parameters(hand);
  const auto r = find_handle(hand, vision_estimate(cup), p, true);
  EXPECT_FALSE(r.found);
  EXPECT_TRUE(r.completed);
  EXPECT_NE(r.message.find("no slice wider than the body"), std::string::npos) << r.message;
  EXPECT_LT(r.slice_width, 0.1);
  EXPECT_GT(hand.tool_pose().translation().z() - p.gripper.finger_length, cup.height) << "lifted above the cup";
}

TEST(FindHandle, ACancelPassesThrough) {
  IdealCup cup;
  CupHand hand(cup);
  hand.stop_after_ = 4;
  EXPECT_THROW(find_handle(hand, vision_estimate(cup), parameters(hand), true), BehaviourStopped);
}

TEST(ScanObject, TheWholeTurnGivesA360DegreeCloudOnTheSurfaceWithTheHandle) {
  IdealCup cup;
  CupHand hand(cup);
  const auto r = find_handle(hand, vision_estimate(cup), parameters(hand), false);
  ASSERT_TRUE(r.completed) << r.message;
  EXPECT_TRUE(r.found);
  ASSERT_GT(r.scan.size(), 200u);
  int on_handle = 0, left = 0;
  double worst = 0.0;
  for (const auto& s : r.scan) {
    const double d = cup.distance_to_surface(s.p_Base);
    const bool handle =
        std::abs(std::remainder(std::atan2(s.p_Base.y() - cup.axis.y(), s.p_Base.x() - cup.axis.x()) - *cup.bearing,
                                2 * M_PI)) < 0.25 &&
        (s.p_Base - cup.axis).head<2>().norm() > cup.radius + 0.003;
    on_handle += handle ? 1 : 0;
    if (!handle) worst = std::max(worst, d);
    left += s.finger == 0 ? 1 : 0;
  }
  EXPECT_LT(worst, 1e-6) << "ideal sensors: every body point on the body";
  EXPECT_GT(on_handle, 5);
  EXPECT_GT(left, 50);
  EXPECT_LT(left, static_cast<int>(r.scan.size()) - 50) << "both fingers contribute";
  // Both fingers together go round the whole circle.
  std::vector<bool> sector(12, false);
  for (const auto& s : r.scan) {
    const double a = std::atan2(s.p_Base.y() - cup.axis.y(), s.p_Base.x() - cup.axis.x());
    sector[static_cast<size_t>(std::min(11.0, std::floor((a + M_PI) / (2 * M_PI) * 12)))] = true;
  }
  for (size_t k = 0; k < sector.size(); ++k) EXPECT_TRUE(sector[k]) << "no points in sector " << k;
}

TEST(FitCircle, RecoversACircleAndRefusesALine) {
  std::vector<Eigen::Vector2d> points;
  for (int k = 0; k < 20; ++k) points.emplace_back(1.0 + 0.05 * std::cos(k * 0.3), -2.0 + 0.05 * std::sin(k * 0.3));
  Eigen::Vector2d c;
  double r;
  ASSERT_TRUE(fit_circle(points, &c, &r));
  EXPECT_NEAR(c.x(), 1.0, 1e-9);
  EXPECT_NEAR(c.y(), -2.0, 1e-9);
  EXPECT_NEAR(r, 0.05, 1e-9);
  EXPECT_FALSE(fit_circle({{0, 0}, {1, 1}, {2, 2}}, &c, &r));
}

TEST(HandleSearchParameters, TheStructsDefaultsAreTheSchemas) {
  const HandleSearchParameters schema = handle_search_parameters(pb::ExplorationConfig());
  const HandleSearchParameters code;
  EXPECT_EQ(schema.open_width, code.open_width);
  EXPECT_EQ(schema.cup_height, code.cup_height);
  EXPECT_EQ(schema.approach_clearance, code.approach_clearance);
  EXPECT_EQ(schema.eps_table, code.eps_table);
  EXPECT_EQ(schema.descend_step, code.descend_step);
  EXPECT_EQ(schema.fast_speed, code.fast_speed);
  EXPECT_EQ(schema.slow_speed, code.slow_speed);
  EXPECT_EQ(schema.turn_step, code.turn_step);
  EXPECT_EQ(schema.scan_step, code.scan_step);
  EXPECT_EQ(schema.sweep, code.sweep);
  EXPECT_EQ(schema.body_width, code.body_width);
  EXPECT_EQ(schema.handle_margin, code.handle_margin);
  EXPECT_EQ(schema.left_sensors, code.left_sensors);
  EXPECT_EQ(schema.right_sensors, code.right_sensors);
  EXPECT_EQ(schema.samples_per_step, code.samples_per_step);
  EXPECT_EQ(schema.max_descend_steps, code.max_descend_steps);
}

// The simulator's YCB mug, its sensors and arm: the handle (+x of the mesh) found where the
// ground truth has it, and the mug not moved.
TEST(FindHandle, FindsTheHandleOfTheSimulatedYcbMug) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    sim::MeshCache meshes;
    sim::Simulation sim(
        sim::build_world(sim::load_scene_file(std::string(PROXFUSION_SOURCE_DIR) + "/deploy/scenes/mug.textproto"),
                         seed, meshes),
        0);
    testing::SimHand hand(sim);
    const auto& mug = sim.world().objects[0];
    const Eigen::Matrix3d R = mug.X_BaseObject.linear();
    const double true_bearing = std::atan2(R(1, 0), R(0, 0));
    HandleSearchParameters p = handle_search_parameters(pb::ExplorationConfig());
    p.gripper = sim.world().robot.gripper;
    const Vector3 estimate = mug.X_BaseObject.translation() + Vector3(0.004, -0.003, 0.04);
    const auto r = find_handle(hand, estimate, p, true);
    ASSERT_TRUE(r.found) << "seed " << seed << ": " << r.message;
    EXPECT_LT(angle_between(r.bearing, true_bearing), 20.0 * M_PI / 180)
        << "seed " << seed << ": found " << r.bearing * 180 / M_PI << " deg, truth " << true_bearing * 180 / M_PI;
    EXPECT_EQ(r.contacts, 0) << r.message;
    EXPECT_LT(mug.displacement(), 1e-4) << "seed " << seed << ": the mug moved";
  }
}

}  // namespace
}  // namespace proxfusion::exploration
