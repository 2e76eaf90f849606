#pragma once
// The `proxfusion` command line: one Command per sub-command, listed in main.cpp.
//
// Exit codes (README "The command line"): 0 done; 1 a file could not be read, parsed or written,
// or the system did not answer (the message names the file or the peer and the reason); 2 a
// wrong or missing argument (the usage and a one-line reason on stderr); 3 the command ran but
// found nothing (segment: no table, recognize: no instance). `--help` prints the usage, exit 0.
#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "proxfusion/transport/dds_node.h"

namespace proxfusion::cli {

using Args = std::vector<std::string>;

/// A wrong or missing argument: main() prints the command's usage and this reason, exit 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Command {
  const char* name;
  const char* summary;
  const char* usage;  ///< the usage lines, ending with a newline
  int (*run)(Args);
};

extern const Command kTopicsCommand;
extern const Command kEchoCommand;
extern const Command kSimRenderCommand;
extern const Command kHealthCommand;
extern const Command kArmCommand;
extern const Command kSimFingerSamplesCommand;
extern const Command kDetectTagsCommand;
extern const Command kFingerCalibrateCommand;
extern const Command kBuildModelsCommand;
extern const Command kSegmentCommand;
extern const Command kRecognizeCommand;
extern const Command kShmCleanCommand;

/// Runs `command` on `args` as the `proxfusion` binary does: `--help`/`-h` prints the usage (exit
/// 0), a UsageError prints the usage and its reason (exit 2), any other exception its message
/// (exit 1).
int run_command(const Command& command, const Args& args);

/// Removes --domain N, --profile NAME and --profiles FILE from `args` and returns the DDS options:
/// flags first, then PROXFUSION_* environment variables, then the defaults (domain 0, the
/// "loopback" profile of the project's deploy/dds/profiles.xml).
DdsOptions take_dds_options(Args& args, const std::string& participant_name);
/// Removes `--name VALUE` from args; returns VALUE or `fallback`. UsageError when VALUE is
/// missing or is itself an option (`--out --json`), or when the option is given twice.
std::string take_option(Args& args, const std::string& name, const std::string& fallback);
/// Removes every `--name VALUE` from args; returns the values in order.
std::vector<std::string> take_repeated_option(Args& args, const std::string& name);
/// Removes `--name` from args; returns whether it was there.
bool take_flag(Args& args, const std::string& name);
/// UsageError unless `args` (what is left after the options were taken) is `count` positional
/// arguments, naming an unknown option first. `what` names them ("CLOUD.pcd").
void expect_positional(const Args& args, size_t count, const std::string& what);

/// proxfusion-probe monitor --dir DIR: keeps every heartbeat of the domain in DIR for `health --dir`
/// (cmd_health.cpp).
int run_health_monitor(Args args);

/// `text` as a finite number in [min, max]; UsageError naming `name` otherwise.
double to_number(const std::string& name, const std::string& text, double min, double max);
/// `text` as an integer in [min, max]; UsageError naming `name` otherwise.
int64_t to_integer(const std::string& name, const std::string& text, int64_t min, int64_t max);
/// `text` as `count` comma-separated finite numbers ("X,Y,Z,YAW"); UsageError otherwise.
std::vector<double> to_numbers(const std::string& name, const std::string& text, size_t count);
/// A duration option in seconds (0 .. one day) as milliseconds.
std::chrono::milliseconds to_duration(const std::string& name, const std::string& seconds_text);

/// Throws std::runtime_error "PATH: reason" unless `path` is a regular file this process can read
/// (the reason: no such file, a directory, permission denied).
void check_readable_file(const std::string& path);

/// A scene argument: an existing file (or a path), else the name of a scene in deploy/scenes
/// ("cubes"). Throws std::runtime_error naming it when neither exists.
std::string resolve_scene(const std::string& scene);

}  // namespace proxfusion::cli
