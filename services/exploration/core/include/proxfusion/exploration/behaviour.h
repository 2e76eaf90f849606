#pragma once
// The behaviours the exploration service runs as goals, as plug-ins: each is a class with an id
// (the goal's `behavior`), a check of the request, and a run against the Hand. The service looks
// the goal's id up in a BehaviourRegistry; an unknown id is rejected naming the ones it knows.
// Adding a behaviour is a new Behaviour subclass and one `registry.add(...)` line in the service
// (services/exploration/README.md, "Adding a behaviour").
//
// Requests and outcomes are behaviour-neutral: the fields behaviours share, plus named values
// (requests) and named points/values, a proximity scan and found objects (outcomes), so the DDS
// types never change for a new behaviour. Frames: base (robot base, z up); units SI.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "proxfusion/common/geometry.h"
#include "proxfusion/common/time.h"
#include "proxfusion/exploration/hand.h"

namespace proxfusion::exploration {

struct BehaviourRequest {
  std::string behaviour;                 ///< registry id
  Vector3 estimate = Vector3::Zero();    ///< vision's estimate of the object centre, base frame
  double object_size = 0.0;              ///< m
  double search_radius = 0.0;            ///< m; <= 0: the behaviour's default
  Vector3 region_min = Vector3::Zero();  ///< a box in the base frame, for region behaviours
  Vector3 region_max = Vector3::Zero();
  std::map<std::string, double> parameters;  ///< behaviour-specific, SI units

  /// parameters[name], or `fallback` when absent.
  double parameter(const std::string& name, double fallback) const {
    const auto it = parameters.find(name);
    return it == parameters.end() ? fallback : it->second;
  }
};

/// A proximity reading as a point: S_i + x_i along the sensor's axis.
struct ScanPoint {
  Vector3 p_Base = Vector3::Zero();
  int finger = 0;  ///< 0 left, 1 right
  int sensor = 0;  ///< 0..15
  StampNs stamp = 0;
};

struct FoundObject {
  std::string label = "unknown";
  double confidence = 0.0;
  Isometry3 X_BaseModel = Isometry3::Identity();
  Vector3 centre = Vector3::Zero();
  Vector3 extent = Vector3::Zero();
  double top = 0.0;  ///< base z, m
  std::vector<Vector3> points;
};

struct BehaviourOutcome {
  bool succeeded = false;  ///< false: ran and could not achieve the goal (message says why)
  std::string message;
  int attempts = 0;
  int motions = 0;
  std::map<std::string, Vector3> points;  ///< named results, base frame ("centroid", ...)
  std::map<std::string, double> values;   ///< named results, SI units ("table_height", ...)
  std::vector<Vector3> contact_points;    ///< where the pads touched, base frame
  std::vector<ScanPoint> scan;
  std::vector<FoundObject> objects;
};

class Behaviour {
 public:
  virtual ~Behaviour() = default;
  /// The registry id, which goals name.
  virtual std::string id() const = 0;
  /// Empty when `request` can run; otherwise why not (the goal is rejected with it, nothing moves).
  virtual std::string check(const BehaviourRequest& request) const = 0;
  /// Runs on the hand (blocking; Hand calls throw BehaviourStopped on cancel or timeout, which
  /// passes through). Reports progress through hand.report().
  virtual BehaviourOutcome run(Hand& hand, const BehaviourRequest& request) const = 0;
};

class BehaviourRegistry {
 public:
  /// Throws std::logic_error when the id is taken.
  void add(std::unique_ptr<Behaviour> behaviour);
  /// Null when no behaviour has this id.
  const Behaviour* find(const std::string& id) const;
  /// The known ids, sorted, comma-separated (for rejection messages and logs).
  std::string ids() const;

 private:
  std::map<std::string, std::unique_ptr<Behaviour>> behaviours_;
};

/// Looks the behaviour up and checks the request: empty when it can run, else the reason.
std::string check_request(const BehaviourRegistry& registry, const BehaviourRequest& request);

}  // namespace proxfusion::exploration
