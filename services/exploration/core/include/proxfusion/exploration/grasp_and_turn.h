#pragma once
// Grasp the cup by its handle, turn it about its axis and set it down (between the trials of
// Table II: "the grippers would grasp the cup and rotate a random angle to put the handle in a
// new location"), on the Hand:
//   0. a hand left low goes straight up first;
//   1. over the handle with the closing axis (tool +x) tangent to the circle about the cup's
//      axis, so the fingers come down either side of the handle's plane; the fingers centred on
//      the handle's radial middle, but clear of the body (its outline, the lip included);
//   2. open, and down to the handle's height in guarded steps: a fingertip that sees a surface
//      above the grasp height has the handle (or the body) under its finger, and the descent
//      stops there instead of landing on it;
//   3. the pads' sensors facing the handle re-aim the grasp at it: the handle's middle is half
//      the difference of the two sides' readings from the fingers' centre (Equation 1's
//      reflectivity bias is in both and cancels), and the grasp turns about the cup's axis to
//      put the fingers' centre there. Closing then does not shove the cup with the first pad,
//      and the pads meet the handle's sides square (find_handle's bearing is up to 10 deg off;
//      a pad meeting a side 10 deg askew presses it at one edge, not under its sensors);
//   4. close without stop-on-first-contact (both fingers close until both press), and check the
//      grasp: a pad sensor of each finger in contact, the gripper stalled wider than
//      min_grasp_width. Otherwise open and lift clear: "closed on nothing", "one finger only";
//   5. lift by `lift`, turn the tool about the cup's axis by `turn` in steps of at most
//      turn_step (each motion a straight line to a point of the arc, with the yaw), lower back
//      (set_down_clearance above where it was), open (the cup is released), lift clear above it.
// It never goes home: the caller does (so the camera can see the cup).
#include <array>
#include <string>
#include <vector>

#include "proxfusion/exploration/behaviour.h"
#include "proxfusion/exploration/hand.h"

namespace proxfusion::pb {
class ExplorationConfig;
}

namespace proxfusion::exploration {

/// Defaults: the YCB mug between the wide fingers. The schema (idl/proto/exploration.proto,
/// GraspSettings) holds the same values (checked by a test); units m and rad.
struct GraspParameters {
  double open_width = 0.06;                     ///< pad gap round the handle before closing
  double min_grasp_width = 0.004;               ///< narrower: closed on nothing
  double handle_depth = 0.017;                  ///< radial; fingers centred half of it inside the estimate
  double body_radius = 0.050;                   ///< the body's outline, the lip included
  double body_clearance = 0.002;                ///< between the fingers and the body's outline
  double tip_below_estimate = 0.014;            ///< fingertips this far below the estimate's height
  double cup_height = 0.081;                    ///< above the grasp height, for the approach
  double approach_clearance = 0.03;             ///< of the tips over the cup's top
  double descend_step = 0.01;                   ///< guarded descent step
  double obstacle_margin = 0.006;               ///< a tip reading this much short of the grasp height stops the descent
  double turn_step = 0.174533;                  ///< rad (10 deg) per motion of the turn
  double fast_speed = 0.10;                     ///< m/s in free space
  double slow_speed = 0.02;                     ///< m/s near or with the cup
  double gripper_speed = 0.02;                  ///< m/s
  double lift = 0.02;                           ///< when the request gives none
  double set_down_clearance = 0.001;            ///< released this far above where it was grasped
  double max_centring_shift = 0.02;             ///< most the pads' readings may move the grasp (along the arc)
  double min_axis_distance = 0.03;              ///< an estimate nearer the axis is not a handle
  double max_axis_distance = 0.12;              ///< nor one farther
  std::array<int, 4> left_sensors{3, 4, 5, 6};  ///< face the handle at the grasp height
  std::array<int, 4> right_sensors{11, 12, 13, 14};
  int samples_per_step = 3;
  robot::GripperGeometry gripper;
};

struct GraspAndTurnResult {
  bool grasped = false;
  bool released = false;
  double turned = 0.0;                                 ///< rad turned with the cup held (signed like the request)
  double grasp_width = 0.0;                            ///< m, where the gripper stalled on the handle
  std::string message;                                 ///< what happened (why it failed)
  Isometry3 X_BaseTool_grasp = Isometry3::Identity();  ///< the tool where it closed
  std::vector<Vector3> contact_points;                 ///< pad sensors in contact at the grasp
  int motions = 0;
};

/// Runs it. `handle` is the handle point (base frame, find_handle's points["handle"]), `axis`
/// the cup's axis (x, y in base), `turn` rad about +z (signed), `lift` m. Throws
/// BehaviourStopped when cancelled or the robot stops answering.
GraspAndTurnResult grasp_and_turn(Hand& hand, const Vector3& handle, const Eigen::Vector2d& axis, double turn,
                                  double lift, const GraspParameters& p);

/// The settings from the service's config (grasp and gripper). Throws std::invalid_argument on
/// sensors that are not the fingers' inner ones.
GraspParameters grasp_parameters(const pb::ExplorationConfig& config);

/// "grasp_and_turn": request.estimate = the handle point (base); parameters["axis_x"],
/// parameters["axis_y"] (the cup's axis, base, m), parameters["turn"] (rad about +z through the
/// axis, |turn| <= 2 pi), optional parameters["lift"] (m, default GraspParameters::lift).
/// Outcome: succeeded when grasped, turned the whole way and released; values["grasped"] (1/0),
/// values["turned"] (rad), values["grasp_width"] (m); points["grasp"] (the tool where it
/// closed); contact_points (pad sensors in contact at the grasp); message.
class GraspAndTurnBehaviour : public Behaviour {
 public:
  explicit GraspAndTurnBehaviour(GraspParameters parameters) : p_(std::move(parameters)) {}
  std::string id() const override { return "grasp_and_turn"; }
  std::string check(const BehaviourRequest& request) const override;
  BehaviourOutcome run(Hand& hand, const BehaviourRequest& request) const override;

 private:
  GraspParameters p_;
};

}  // namespace proxfusion::exploration
