#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <limits>
#include <sstream>

#include "cli.h"

namespace proxfusion::cli {

namespace {

bool is_option(const std::string& text) {
  return text.size() > 1 && text[0] == '-' && !std::isdigit(text[1]) && text[1] != '.';
}

std::string range_text(double min, double max) {
  std::ostringstream out;
  out << "[" << min << ", " << max << "]";
  return out.str();
}

// An error message as one printable line: libraries quote the bytes of a bad file in their
// messages (protobuf's JSON parser does), which must not reach the terminal raw. Invalid UTF-8
// and control characters become '?', the text is cut at its first newline and at 500 bytes.
std::string printable_line(const std::string& text) {
  std::string out;
  for (size_t i = 0; i < text.size() && out.size() < 500;) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\n') break;
    size_t length = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    bool valid = length > 0 && i + length <= text.size();
    for (size_t k = 1; valid && k < length; ++k) valid = (static_cast<unsigned char>(text[i + k]) >> 6) == 0x2;
    if (!valid || (length == 1 && (c < 0x20 || c == 0x7F))) {
      out.push_back('?');
      ++i;
      continue;
    }
    out.append(text, i, length);
    i += length;
  }
  return out;
}

}  // namespace

int run_command(const Command& command, const Args& args) {
  const std::string prefix = std::string("proxfusion ") + command.name + ": ";
  if (std::find(args.begin(), args.end(), "--help") != args.end() ||
      std::find(args.begin(), args.end(), "-h") != args.end()) {
    std::cout << command.usage;
    return 0;
  }
  try {
    return command.run(args);
  } catch (const UsageError& error) {
    std::cerr << command.usage << prefix << printable_line(error.what()) << "\n";
    return 2;
  } catch (const std::exception& error) {
    std::cerr << prefix << printable_line(error.what()) << "\n";
    return 1;
  } catch (...) {
    std::cerr << prefix << "failed with an unknown error\n";
    return 1;
  }
}

std::string take_option(Args& args, const std::string& name, const std::string& fallback) {
  const auto it = std::find(args.begin(), args.end(), name);
  if (it == args.end()) return fallback;
  if (it + 1 == args.end() || (is_option(*(it + 1)) && (it + 1)->rfind("--", 0) == 0)) {
    throw UsageError(name + " needs a value");
  }
  std::string value = *(it + 1);
  args.erase(it, it + 2);
  if (std::find(args.begin(), args.end(), name) != args.end()) {
    throw UsageError(name + " is given twice");
  }
  return value;
}

std::vector<std::string> take_repeated_option(Args& args, const std::string& name) {
  std::vector<std::string> values;
  for (auto it = std::find(args.begin(), args.end(), name); it != args.end();
       it = std::find(args.begin(), args.end(), name)) {
    if (it + 1 == args.end()) throw UsageError(name + " needs a value");
    values.push_back(*(it + 1));
    args.erase(it, it + 2);
  }
  return values;
}

bool take_flag(Args& args, const std::string& name) {
  const auto it = std::find(args.begin(), args.end(), name);
  if (it == args.end()) return false;
  args.erase(it);
  return true;
}

void expect_positional(const Args& args, size_t count, const std::string& what) {
  for (const std::string& arg : args) {
    if (is_option(arg)) throw UsageError("unknown option " + arg);
  }
  if (args.size() == count) return;
  if (args.size() < count) throw UsageError("missing " + what);
  std::string extra;
  for (size_t i = count; i < args.size(); ++i) extra += " '" + args[i] + "'";
  throw UsageError(count == 0 ? "unexpected argument(s)" + extra
                              : "expects " + what + " only, got" + extra + " besides");
}

double to_number(const std::string& name, const std::string& text, double min, double max) {
  double value = 0.0;
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  value = std::strtod(begin, &end);
  if (text.empty() || std::isspace(static_cast<unsigned char>(text[0])) || end != begin + text.size() ||
      !std::isfinite(value)) {
    throw UsageError(name + " needs a number (got '" + text + "')");
  }
  if (value < min || value > max) {
    throw UsageError(name + " must be in " + range_text(min, max) + " (got " + text + ")");
  }
  return value;
}

int64_t to_integer(const std::string& name, const std::string& text, int64_t min, int64_t max) {
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  const long long value = std::strtoll(begin, &end, 10);
  if (text.empty() || std::isspace(static_cast<unsigned char>(text[0])) || end != begin + text.size() ||
      errno == ERANGE) {
    throw UsageError(name + " needs an integer (got '" + text + "')");
  }
  if (value < min || value > max) {
    throw UsageError(name + " must be an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "] (got " +
                     text + ")");
  }
  return value;
}

std::vector<double> to_numbers(const std::string& name, const std::string& text, size_t count) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, ',')) {
    values.push_back(to_number(name, part, -std::numeric_limits<double>::max(), std::numeric_limits<double>::max()));
  }
  if (text.empty() || text.back() == ',') to_number(name, "", 0.0, 0.0);  // an empty value: throws
  if (values.size() != count) {
    throw UsageError(name + " takes " + std::to_string(count) + " comma-separated numbers (got '" + text + "')");
  }
  return values;
}

std::chrono::milliseconds to_duration(const std::string& name, const std::string& seconds_text) {
  const double seconds = to_number(name, seconds_text, 0.0, 86400.0);
  return std::chrono::milliseconds(static_cast<int64_t>(std::llround(seconds * 1000.0)));
}

void check_readable_file(const std::string& path) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) throw std::runtime_error(path + ": " + std::strerror(errno));
  if (S_ISDIR(info.st_mode)) throw std::runtime_error(path + ": is a directory, not a file");
  if (!S_ISREG(info.st_mode)) throw std::runtime_error(path + ": not a regular file");
  if (::access(path.c_str(), R_OK) != 0) throw std::runtime_error(path + ": " + std::strerror(errno));
}

std::string resolve_scene(const std::string& scene) {
  struct stat info {};
  if (::stat(scene.c_str(), &info) == 0 || scene.find('/') != std::string::npos ||
      scene.find('.') != std::string::npos) {
    check_readable_file(scene);
    return scene;
  }
  const std::string path = std::string(PROXFUSION_SOURCE_DIR) + "/deploy/scenes/" + scene + ".textproto";
  if (::stat(path.c_str(), &info) != 0) {
    throw std::runtime_error("no scene file '" + scene + "', nor a scene of that name in " + PROXFUSION_SOURCE_DIR +
                             "/deploy/scenes");
  }
  return path;
}

DdsOptions take_dds_options(Args& args, const std::string& participant_name) {
  DdsOptions options;
  options.log_peers = false;            // a command's output is its answer
  options.shm_segment_size = 4u << 20;  // commands write little (see DdsOptions)
  options.participant_profile = "loopback";
#ifdef PROXFUSION_DEFAULT_PROFILES_FILE
  options.profiles_file = PROXFUSION_DEFAULT_PROFILES_FILE;
#endif
  options.participant_name = participant_name;
  options = apply_dds_environment(options);
  const std::string domain = take_option(args, "--domain", "");
  // Fast DDS maps domain ids to ports; 232 is the highest that fits (ROS 2 uses 0..101, 215..232).
  if (!domain.empty()) options.domain_id = static_cast<uint32_t>(to_integer("--domain", domain, 0, 232));
  options.participant_profile = take_option(args, "--profile", options.participant_profile);
  if (options.participant_profile.empty()) throw UsageError("--profile needs a name");
  const std::string profiles = take_option(args, "--profiles", "");
  if (!profiles.empty()) {
    check_readable_file(profiles);
    options.profiles_file = profiles;
  }
  return options;
}

}  // namespace proxfusion::cli
