#pragma once
// Algorithm 1's find_object_centroid: find the centre of a cube that vision placed roughly, by
// touch and proximity, without pushing it. Written as the paper writes it, as a sequence of
// guarded moves, on the Hand interface:
//   0. above the estimate, gripper wide open (the cube fits between the fingers anywhere within
//      the search radius), lower until the tip sensors (7, 15) see the table a little more than
//      a cube's height below; at that height sweep along Y once with the tips: a tip that sees a
//      surface above the table has a cube under its finger (a false bottom), and the next
//      attempt starts where that cube is rather than letting the finger land on or sweep into it;
//   1. descend until the tips see the table at eps_table, then touch it: the table height;
//   2. sweep along Y until the inner sensors 6/14 see the cube between the fingers (the paper's
//      "timeout, retry from a shifted estimate", over the search radius);
//   3. move along X until sensor 6 reports contact, slowing down as x6 falls (proximity
//      prevents the push);
//   4. centre the hand until x6 and x14 agree: the X centre is the middle of the two faces they
//      see from the same distance (any reflectivity bias of Equation 1 cancels); close on the
//      cube: P0, P1 (where the pads touch the X faces, reported);
//   5. open a little and move along Y both ways until sensors 6 and 14 are clear of the cube:
//      P2, P3 (the Y edges);
//   6. centre = (mid P0-P1 in X, mid P2-P3 in Y, table height + half the cube).
// Work happens in the object's frame (yaw about base z; 0 for the paper's axis-aligned cubes).
#include <string>
#include <vector>

#include "proxfusion/exploration/behaviour.h"
#include "proxfusion/exploration/hand.h"

namespace proxfusion::pb {
class ExplorationConfig;
}

namespace proxfusion::exploration {

/// The defaults here equal the schema's (idl/proto/exploration.proto, checked by
/// find_object_centroid_test); a service builds them from its config with centroid_parameters().
struct CentroidParameters {
  double open_width = 0.10;     ///< m; wide enough for cube + 2 x search radius
  double search_radius = 0.03;  ///< m (the paper's 3 cm)
  double eps_table = 0.006;     ///< m; the tips hover this far above the table (sensor 6 then faces the cube's middle)
  double eps_cube = 0.015;      ///< m; an inner reading beyond this is "clear of the cube"
  double approach_height = 0.05;     ///< m of fingertip clearance above the estimate to start from
  double fast_speed = 0.10;          ///< m/s away from surfaces
  double slow_speed = 0.01;          ///< m/s within sensor range of a surface
  double coarse_step = 0.005;        ///< m per guarded step with nothing in range
  double fine_step = 0.0003;         ///< m per guarded step just before contact
  double edge_gap = 0.004;           ///< m between each pad and the cube while finding the Y edges
  double edge_step = 0.0005;         ///< m per step near a Y edge
  double centre_tolerance = 0.0005;  ///< m of |x6 - x14| accepted as centred
  int max_attempts = 5;              ///< attempts (the first and shifted estimates) before giving up
  double yaw = 0.0;                  ///< rad, the cube's faces relative to base x
  double sweep_margin = 0.015;       ///< m beyond the search radius that the Y sweep covers
  int max_steps = 3000;              ///< guarded motions before the behaviour gives up
  robot::GripperGeometry gripper;    ///< finger length etc. (tool z from fingertip heights)
};

struct CentroidResult {
  bool found = false;
  std::string message;
  Vector3 centroid = Vector3::Zero();   ///< base frame
  std::vector<Vector3> contact_points;  ///< P0..P3, base frame
  double table_height = 0.0;            ///< m (base z)
  int attempts = 0;
  int guarded_steps = 0;  ///< motions commanded
};

/// Runs the behaviour. `estimate` is the vision centroid in base; `size` the cube's edge (m).
/// Returns not-found (with why) when the cube cannot be found or a motion fails; throws
/// BehaviourStopped when cancelled or the robot stops answering.
CentroidResult find_object_centroid(Hand& hand, const Vector3& estimate, double size, const CentroidParameters& p);

/// The settings from the service's config (centroid_search and gripper).
CentroidParameters centroid_parameters(const pb::ExplorationConfig& config);

/// find_object_centroid as the registered behaviour "find_object_centroid". Request: estimate
/// (base frame), object_size (the cube's edge, in (0, 0.2) m), search_radius (<= 0: the
/// configured one), parameters["yaw"] (rad, the cube's faces against base x; default 0).
/// Outcome: points["centroid"], values["table_height"], contact_points P0..P3.
class FindObjectCentroidBehaviour : public Behaviour {
 public:
  explicit FindObjectCentroidBehaviour(CentroidParameters parameters) : parameters_(std::move(parameters)) {}
  std::string id() const override { return "find_object_centroid"; }
  std::string check(const BehaviourRequest& request) const override;
  BehaviourOutcome run(Hand& hand, const BehaviourRequest& request) const override;

 private:
  CentroidParameters parameters_;
};

}  // namespace proxfusion::exploration
