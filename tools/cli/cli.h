#pragma once
// The `proxfusion` command line: one function per sub-command, listed in main.cpp.
#include <string>
#include <vector>

#include "proxfusion/transport/dds_node.h"

namespace proxfusion::cli {

using Args = std::vector<std::string>;

/// Removes --domain N, --profile NAME and --profiles FILE from `args` and returns the DDS options:
/// flags first, then PROXFUSION_* environment variables, then the defaults (domain 0, the
/// "loopback" profile of the project's deploy/dds/profiles.xml).
DdsOptions take_dds_options(Args& args, const std::string& participant_name);
/// Removes `--name VALUE` from args; returns VALUE or `fallback`.
std::string take_option(Args& args, const std::string& name, const std::string& fallback);
/// Removes `--name` from args; returns whether it was there.
bool take_flag(Args& args, const std::string& name);

int run_topics(Args args);
int run_echo(Args args);
int run_sim_render(Args args);
int run_health(Args args);
int run_health_monitor(Args args);
int run_arm(Args args);
int run_sim_finger_samples(Args args);
/// Detects AprilTags in an image file (artag_extrinsics' detector); see cmd_detect_tags.cpp.
int run_detect_tags(Args args);
int run_finger_calibrate(Args args);
int run_build_models(Args args);
int run_segment(Args args);
int run_recognize(Args args);
int run_shm_clean(Args args);

}  // namespace proxfusion::cli
