#include "proxfusion/common/diagnostics.h"

namespace proxfusion {

const char* to_string(Health health) {
  switch (health) {
    case Health::kStarting:
      return "STARTING";
    case Health::kOk:
      return "OK";
    case Health::kWarn:
      return "WARN";
    case Health::kError:
      return "ERROR";
    case Health::kStopping:
      return "STOPPING";
  }
  return "UNKNOWN";
}

Counter& Diagnostics::counter(const std::string& name) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto& slot = counters_[name];
  if (!slot) slot = std::make_unique<Counter>();
  return *slot;
}

uint64_t Diagnostics::value(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = counters_.find(name);
  return it == counters_.end() ? 0 : it->second->value();
}

void Diagnostics::set_health(Health health, const std::string& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  health_ = health;
  message_ = message;
}

Health Diagnostics::health() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return health_;
}

std::string Diagnostics::message() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return message_;
}

std::vector<std::pair<std::string, uint64_t>> Diagnostics::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::pair<std::string, uint64_t>> out;
  out.reserve(counters_.size());
  for (const auto& [name, counter] : counters_) out.emplace_back(name, counter->value());
  return out;
}

}  // namespace proxfusion
