// proxfusion arm X,Y,Z,YAW [--speed M_PER_S] [--timeout SECONDS] [DDS options]
// Moves the tool (fingers pointing down, closing axis turned YAW rad from base +x) to X,Y,Z in
// the base frame (m) through the robot driver's interface, and waits until the arm reports the
// end of the motion. Exit 0 when it arrived.
#include <cmath>
#include <iostream>
#include <optional>
#include <sstream>

#include "cli.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/robot/gripper_model.h"
#include "proxfusion/topics.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::cli {

namespace {

constexpr const char* kUsage =
    "usage: proxfusion arm X,Y,Z,YAW [--speed M_PER_S] [--timeout SECONDS] [--domain N] [--profile NAME]\n"
    "                      [--profiles FILE]\n"
    "  moves the tool (fingers down, closing axis YAW rad from base +x) to X,Y,Z (m, base frame)\n"
    "  and waits for the arm; exit 0 when it arrived\n";

int run_arm(Args args) {
  const double speed = to_number("--speed", take_option(args, "--speed", "0.1"), 1e-3, 2.0);
  const std::string timeout_text = take_option(args, "--timeout", "30");
  const std::chrono::milliseconds timeout = to_duration("--timeout", timeout_text);
  DdsOptions options = take_dds_options(args, "proxfusion-cli/arm");
  expect_positional(args, 1, "X,Y,Z,YAW");
  const std::vector<double> v = to_numbers("X,Y,Z,YAW", args[0], 4);
  for (int i = 0; i < 3; ++i) {
    if (std::abs(v[i]) > 10.0) throw UsageError("X,Y,Z are metres in the base frame (got '" + args[0] + "')");
  }
  Executor executor;
  Diagnostics diagnostics;
  DdsNode node(options, executor, diagnostics);
  namespace ids = proxfusion_msgs::msg;
  std::optional<ids::ArmState> state;
  auto sub = node.subscribe<ids::ArmState>(
      topics::kArmState, qos::kState, [&](const ids::ArmState& s) { state = s; }, SubscribeOptions{1024});
  auto pub = node.advertise<ids::ArmCommand>(topics::kArmCommand, qos::kCommand);
  if (!executor.spin_until([&] { return pub.matched_subscribers() > 0 && state.has_value(); },
                           std::chrono::seconds(10))) {
    std::cerr << "proxfusion arm: no robot driver on domain " << options.domain_id << " (nothing reads "
              << topics::kArmCommand << ")\n";
    return 1;
  }
  ids::ArmCommand command;
  const uint64_t id = static_cast<uint64_t>(wall_now_ns());
  command.command_id(id);
  command.target_tool_pose(msgs::to_pose(robot::tool_pose_pointing_down(Vector3(v[0], v[1], v[2]), v[3])));
  command.max_linear_speed(speed);
  pub.publish(command);
  const bool done = executor.spin_until(
      [&] { return state && state->last_command_id() == id && state->active_command_id() != id; }, timeout);
  if (!done) {
    std::cerr << "proxfusion arm: the arm did not report the end of the motion within " << timeout_text << " s\n";
    return 1;
  }
  const bool ok = state->last_result() == ids::ArmState_Constants::RESULT_SUCCEEDED;
  std::cout << (ok ? "reached" : "did not reach") << " (" << v[0] << ", " << v[1] << ", " << v[2] << ") yaw " << v[3]
            << (state->fault_message().empty() ? "" : ": " + state->fault_message()) << "\n";
  return ok ? 0 : 1;
}

}  // namespace

const Command kArmCommand = {"arm", "move the tool to X,Y,Z,YAW (base frame) and wait for the arm", kUsage, run_arm};

}  // namespace proxfusion::cli
