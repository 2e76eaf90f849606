#pragma once
// Algorithm 2 (find_cup_handle) and the 360° proximity scan of Fig. 2, on the Hand:
//   1. over the cup's vision centroid with the gripper open wide enough that the cup and its
//      handle fit between the fingers, lower until the tip sensors (7, 15) see the table at
//      eps_table (the fingers straddle the cup, so the tips look past it at the table);
//   2. turn the hand about the cup's vertical axis in steps of θ (18°) up to 180° (two fingers
//      cover the whole circle), reading sensors 4-6 and 12-14, level with the handle;
//   3. the handle is between the fingers when the slice the sensors measure, pad gap − x_left −
//      x_right, is wider than the body's by the handle's margin (D_handle − body width).
//      Algorithm 2 compares with D_handle itself, which holds only while the sensors are
//      calibrated for the cup's surface; the body's slice is measured on the way (the median of
//      the slices without the handle), so a reflectivity bias of Equation 1, which lengthens
//      every reading alike, cancels. Algorithm 2 also writes the test as |x_left − x_right|,
//      the same thing for a cup centred between the fingers; the slice needs no centring. Each
//      side's reading is the median of its three sensors (Algorithm 2: the largest), which an
//      edge of the handle seen by one sensor does not pull. The handle is on the side whose
//      reading fell since the last step (Algorithm 2: the side that reads the smaller distance,
//      which is right only for a cup centred between the fingers), and the handle point is that
//      side's sensors' S + x;
//   4. lift straight up, clear of the cup.
// Every proximity reading of the inner sensors along the way is kept as a scan point (base
// frame, finger, sensor, stamp): the 360° cloud. find_handle stops at the handle; scan_object
// turns the whole way. The cup's axis is fitted to the body's scan points (a circle in the table
// plane), so the handle's bearing does not depend on the vision centroid being exact.
// A contact while lowering or turning aborts the behaviour (the cup would be pushed): it is
// reported, never pressed on.
#include <array>
#include <string>
#include <vector>

#include "proxfusion/exploration/behaviour.h"
#include "proxfusion/exploration/hand.h"

namespace proxfusion::pb {
class ExplorationConfig;
}

namespace proxfusion::exploration {

/// Defaults: the YCB mug (025_mug, measured on its mesh at the height of sensors 4-6: body 8.8 cm
/// across, 11.1 cm across the handle; 8.1 cm tall)
/// and the wide Baxter fingers of the paper's handle experiment. The schema
/// (idl/proto/exploration.proto, HandleSearchSettings) holds the same values (checked by a test).
struct HandleSearchParameters {
  double open_width = 0.16;                  ///< m pad to pad while turning
  double cup_height = 0.081;                 ///< m, for the move over the cup
  double approach_clearance = 0.03;          ///< m of tip clearance above the cup's top
  double eps_table = 0.006;                  ///< m, the tips stop this far above the table (ε_table)
  double descend_step = 0.004;               ///< m per guarded step once the tips see the table
  double fast_speed = 0.10;                  ///< m/s with nothing in range
  double slow_speed = 0.02;                  ///< m/s within range of a surface
  double turn_step = 0.157080;               ///< rad (θ = 9°) for find_handle (see the schema)
  double scan_step = 0.104720;               ///< rad (6°) for scan_object
  double sweep = 3.141593;                   ///< rad turned in all (180°)
  double body_width = 0.088;                 ///< m, the body's slice expected until a few are measured
  double handle_margin = 0.0115;             ///< m (D_handle − body): the handle widens a slice by at least this
  std::array<int, 3> left_sensors{4, 5, 6};  ///< level with the handle when the tips are at eps_table
  std::array<int, 3> right_sensors{12, 13, 14};
  int samples_per_step = 3;  ///< finger samples averaged at each step
  int max_descend_steps = 200;
  robot::GripperGeometry gripper;
};

struct HandleSearchResult {
  bool found = false;
  bool completed = false;  ///< lowered and turned (to the handle, or the whole sweep) without a fault
  std::string message;
  Vector3 handle_point = Vector3::Zero();  ///< base frame
  double bearing = 0.0;                    ///< rad, of the handle about the cup's axis, from base +x
  double found_at = 0.0;                   ///< rad the hand had turned when it found the handle
  double slice_width = 0.0;                ///< m, the widest slice measured
  Vector3 axis = Vector3::Zero();          ///< the cup's axis (a point on it, at table height), base
  double table_height = 0.0;               ///< m (base z)
  std::vector<ScanPoint> scan;
  int contacts = 0;  ///< contacts that aborted the behaviour (0 or 1)
  int motions = 0;
};

/// Runs Algorithm 2 from the cup's vision centroid (base frame). `stop_at_handle` false turns the
/// whole sweep (the scan). Throws BehaviourStopped when cancelled or the robot stops answering.
HandleSearchResult find_handle(Hand& hand, const Vector3& estimate, const HandleSearchParameters& p,
                               bool stop_at_handle);

/// Centre (x, y) of the circle through `points` (least squares, Kåsa), and its radius; false when
/// fewer than 3 points or they are collinear.
bool fit_circle(const std::vector<Eigen::Vector2d>& points, Eigen::Vector2d* centre, double* radius);

/// The settings from the service's config (handle_search and gripper).
HandleSearchParameters handle_search_parameters(const pb::ExplorationConfig& config);

/// "find_handle": request.estimate (the cup's vision centroid, base). Outcome: points["handle"],
/// points["axis"], values["bearing"] (rad), values["found_at"] (rad), values["slice_width"] (m),
/// values["table_height"], values["contacts"], the scan so far.
class FindHandleBehaviour : public Behaviour {
 public:
  explicit FindHandleBehaviour(HandleSearchParameters parameters) : p_(std::move(parameters)) {}
  std::string id() const override { return "find_handle"; }
  std::string check(const BehaviourRequest& request) const override;
  BehaviourOutcome run(Hand& hand, const BehaviourRequest& request) const override;

 protected:
  HandleSearchParameters p_;
};

/// "scan_object": the whole 180° turn; outcome as find_handle's (the handle if it was seen), with
/// every proximity point of the turn in the scan.
class ScanObjectBehaviour : public FindHandleBehaviour {
 public:
  using FindHandleBehaviour::FindHandleBehaviour;
  std::string id() const override { return "scan_object"; }
  BehaviourOutcome run(Hand& hand, const BehaviourRequest& request) const override;
};

}  // namespace proxfusion::exploration
