#include "proxfusion/transport/goal_protocol.h"

#include <cstdlib>

#include <fstream>
#include <random>

namespace proxfusion {

double time_budget_scale() {
  static const double scale = [] {
    const char* text = std::getenv("PROXFUSION_TIME_BUDGET_SCALE");
    if (!text || !*text) return 1.0;
    char* end = nullptr;
    const double value = std::strtod(text, &end);
    if (*end != '\0' || !(value >= 1.0 && value <= 100.0)) {
      PF_LOG(Warn) << "PROXFUSION_TIME_BUDGET_SCALE='" << text << "' is not a number from 1 to 100: ignored";
      return 1.0;
    }
    return value;
  }();
  return scale;
}

std::string random_session_id() {
  unsigned char bytes[16] = {};
  std::ifstream urandom("/dev/urandom", std::ios::binary);
  if (!urandom.read(reinterpret_cast<char*>(bytes), sizeof bytes)) {
    // No kernel random source (a very bare container): the time and a seeded engine still make
    // two starts of one client differ.
    std::mt19937_64 engine(static_cast<uint64_t>(wall_now_ns()) ^ std::random_device{}());
    for (auto& b : bytes) b = static_cast<unsigned char>(engine());
  }
  static const char* digits = "0123456789abcdef";
  std::string text;
  for (unsigned char b : bytes) {
    text.push_back(digits[b >> 4]);
    text.push_back(digits[b & 15]);
  }
  return text;
}

std::optional<GoalIdParts> parse_goal_id(const std::string& goal_id) {
  const auto first = goal_id.find('/');
  if (first == std::string::npos || first == 0) return std::nullopt;
  const auto second = goal_id.find('/', first + 1);
  if (second == std::string::npos || second == first + 1) return std::nullopt;
  return GoalIdParts{goal_id.substr(0, first), goal_id.substr(first + 1, second - first - 1)};
}

const char* goal_status_name(uint8_t status) {
  switch (status) {
    case goal_status::ACCEPTED:
      return "ACCEPTED";
    case goal_status::EXECUTING:
      return "EXECUTING";
    case goal_status::SUCCEEDED:
      return "SUCCEEDED";
    case goal_status::FAILED:
      return "FAILED";
    case goal_status::CANCELED:
      return "CANCELED";
    case goal_status::REJECTED:
      return "REJECTED";
    case goal_status::TIMED_OUT:
      return "TIMED_OUT";
    case goal_status::BUSY:
      return "BUSY";
    default:
      return "UNKNOWN";
  }
}

}  // namespace proxfusion
