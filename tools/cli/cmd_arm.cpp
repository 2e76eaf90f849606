// proxfusion arm X,Y,Z,YAW [--speed M_PER_S] [--timeout SECONDS] [DDS options]
// Moves the tool (fingers pointing down, closing axis turned YAW rad from base +x) to X,Y,Z in
// the base frame (m) through the robot driver's interface, and waits until the arm reports the
// end of the motion. Exit 0 when it arrived.
#include <iostream>
#include <optional>
#include <sstream>

#include "cli.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/robot/gripper_model.h"
#include "proxfusion/topics.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::cli {

int run_arm(Args args) {
  const double speed = std::stod(take_option(args, "--speed", "0.1"));
  const double timeout_s = std::stod(take_option(args, "--timeout", "30"));
  DdsOptions options = take_dds_options(args, "proxfusion-cli/arm");
  std::vector<double> v;
  if (args.size() == 1) {
    std::stringstream in(args[0]);
    std::string part;
    while (std::getline(in, part, ',')) v.push_back(std::stod(part));
  }
  if (v.size() != 4) {
    std::cerr
        << "usage: proxfusion arm X,Y,Z,YAW [--speed M_PER_S] [--timeout SECONDS] [--domain N] [--profile NAME]\n";
    return 2;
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
    std::cerr << "no robot driver on domain " << options.domain_id << " (nothing reads " << topics::kArmCommand
              << ")\n";
    return 1;
  }
  ids::ArmCommand command;
  const uint64_t id = static_cast<uint64_t>(wall_now_ns());
  command.command_id(id);
  command.target_tool_pose(msgs::to_pose(robot::tool_pose_pointing_down(Vector3(v[0], v[1], v[2]), v[3])));
  command.max_linear_speed(speed);
  pub.publish(command);
  const bool done =
      executor.spin_until([&] { return state && state->last_command_id() == id && state->active_command_id() != id; },
                          std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000)));
  if (!done) {
    std::cerr << "the arm did not report the end of the motion within " << timeout_s << " s\n";
    return 1;
  }
  const bool ok = state->last_result() == ids::ArmState_Constants::RESULT_SUCCEEDED;
  std::cout << (ok ? "reached" : "did not reach") << " (" << v[0] << ", " << v[1] << ", " << v[2] << ") yaw " << v[3]
            << (state->fault_message().empty() ? "" : ": " + state->fault_message()) << "\n";
  return ok ? 0 : 1;
}

}  // namespace proxfusion::cli
