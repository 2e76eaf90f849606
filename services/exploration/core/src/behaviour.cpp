#include "proxfusion/exploration/behaviour.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "proxfusion/exploration/readings.h"

namespace proxfusion::exploration {

void BehaviourRegistry::add(std::unique_ptr<Behaviour> behaviour) {
  const std::string id = behaviour->id();
  if (!behaviours_.emplace(id, std::move(behaviour)).second) {
    throw std::logic_error("two behaviours with the id '" + id + "'");
  }
}

const Behaviour* BehaviourRegistry::find(const std::string& id) const {
  const auto it = behaviours_.find(id);
  return it == behaviours_.end() ? nullptr : it->second.get();
}

std::string BehaviourRegistry::ids() const {
  std::string out;
  for (const auto& [id, behaviour] : behaviours_) out += (out.empty() ? "" : ", ") + id;
  return out;
}

std::string check_request(const BehaviourRegistry& registry, const BehaviourRequest& request) {
  const Behaviour* behaviour = registry.find(request.behaviour);
  if (!behaviour) return "unknown behaviour '" + request.behaviour + "' (known: " + registry.ids() + ")";
  if (!request.estimate.allFinite() || !request.region_min.allFinite() || !request.region_max.allFinite()) {
    return "estimate or region is not finite";
  }
  for (const auto& [name, value] : request.parameters) {
    if (!std::isfinite(value)) return "parameter '" + name + "' is not finite";
  }
  return behaviour->check(request);
}

}  // namespace proxfusion::exploration

namespace proxfusion::exploration {

AveragedReading average_readings(const std::vector<FingerReading>& samples) {
  if (samples.empty()) throw std::invalid_argument("average_readings: no samples");
  AveragedReading a;
  for (int i = 0; i < robot::kSensorCount; ++i) {
    double sum = 0.0;
    int n = 0;
    for (const auto& s : samples) {
      if (s.contact[i]) a.contact[i] = a.any_contact = true;
      if (s.valid[i]) {
        sum += s.x[i];
        ++n;
      }
    }
    a.valid[i] = 2 * n > static_cast<int>(samples.size());
    a.x[i] = a.valid[i] ? sum / n : std::numeric_limits<double>::infinity();
  }
  a.S = samples.back().S;
  a.gripper_width = samples.back().gripper_width;
  a.stamp = samples.back().stamp;
  return a;
}

}  // namespace proxfusion::exploration
