#include <algorithm>
#include <cstdlib>
#include <stdexcept>

#include "cli.h"

namespace proxfusion::cli {

std::string take_option(Args& args, const std::string& name, const std::string& fallback) {
  const auto it = std::find(args.begin(), args.end(), name);
  if (it == args.end()) return fallback;
  if (it + 1 == args.end()) throw std::invalid_argument(name + " needs a value");
  std::string value = *(it + 1);
  args.erase(it, it + 2);
  return value;
}

bool take_flag(Args& args, const std::string& name) {
  const auto it = std::find(args.begin(), args.end(), name);
  if (it == args.end()) return false;
  args.erase(it);
  return true;
}

DdsOptions take_dds_options(Args& args, const std::string& participant_name) {
  DdsOptions options;
  options.log_peers = false;  // a command's output is its answer
  options.shm_segment_size = 4u << 20;  // commands write little (see DdsOptions)
  options.participant_profile = "loopback";
#ifdef PROXFUSION_DEFAULT_PROFILES_FILE
  options.profiles_file = PROXFUSION_DEFAULT_PROFILES_FILE;
#endif
  options.participant_name = participant_name;
  options = apply_dds_environment(options);
  const std::string domain = take_option(args, "--domain", "");
  if (!domain.empty()) options.domain_id = static_cast<uint32_t>(std::stoul(domain));
  options.participant_profile = take_option(args, "--profile", options.participant_profile);
  options.profiles_file = take_option(args, "--profiles", options.profiles_file);
  return options;
}

}  // namespace proxfusion::cli
