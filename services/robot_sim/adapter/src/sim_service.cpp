#include "proxfusion/robot_sim/sim_service.h"

#include <chrono>
#include <cstring>
#include <optional>

#include "proxfusion/common/log.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::sim {

namespace ids = proxfusion_msgs::msg;

namespace {

uint8_t to_msg(ArmStatus status) {
  switch (status) {
    case ArmStatus::kIdle:
      return ids::ArmState_Constants::STATUS_IDLE;
    case ArmStatus::kMoving:
      return ids::ArmState_Constants::STATUS_MOVING;
    case ArmStatus::kFault:
      return ids::ArmState_Constants::STATUS_FAULT;
  }
  return ids::ArmState_Constants::STATUS_FAULT;
}

uint8_t to_msg(ArmResult result) {
  switch (result) {
    case ArmResult::kNone:
      return ids::ArmState_Constants::RESULT_NONE;
    case ArmResult::kSucceeded:
      return ids::ArmState_Constants::RESULT_SUCCEEDED;
    case ArmResult::kPreempted:
      return ids::ArmState_Constants::RESULT_PREEMPTED;
    case ArmResult::kRejected:
      return ids::ArmState_Constants::RESULT_REJECTED;
    case ArmResult::kCollision:
      return ids::ArmState_Constants::RESULT_COLLISION;
    case ArmResult::kContact:
      return ids::ArmState_Constants::RESULT_CONTACT;
  }
  return ids::ArmState_Constants::RESULT_NONE;
}

uint8_t to_msg(GripperResult result) {
  switch (result) {
    case GripperResult::kNone:
      return ids::GripperState_Constants::RESULT_NONE;
    case GripperResult::kReached:
      return ids::GripperState_Constants::RESULT_REACHED;
    case GripperResult::kContact:
      return ids::GripperState_Constants::RESULT_CONTACT;
    case GripperResult::kPreempted:
      return ids::GripperState_Constants::RESULT_PREEMPTED;
    case GripperResult::kRejected:
      return ids::GripperState_Constants::RESULT_REJECTED;
  }
  return ids::GripperState_Constants::RESULT_NONE;
}

sensor_msgs::msg::CameraInfo camera_info(const Intrinsics& k, StampNs stamp, const std::string& frame) {
  sensor_msgs::msg::CameraInfo info;
  info.header(msgs::make_header(stamp, frame));
  info.width(static_cast<uint32_t>(k.width));
  info.height(static_cast<uint32_t>(k.height));
  info.distortion_model("plumb_bob");
  info.d({0.0, 0.0, 0.0, 0.0, 0.0});  // the simulated camera is an ideal pinhole
  info.k({k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0});
  info.r({1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0});
  info.p({k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0});
  return info;
}

uint64_t mix(uint64_t a, uint64_t b) {
  uint64_t x = a * 0x9e3779b97f4a7c15ull ^ (b + 0x632be59bd9b4e019ull);
  x ^= x >> 31;
  return x * 0xbf58476d1ce4e5b9ull;
}

}  // namespace

struct SimService::Impl {
  ServiceContext& context;
  pb::RobotSimConfig config;
  std::string scene_dir;
  MeshCache meshes;
  SceneFile scene_file;
  std::unique_ptr<Simulation> sim;
  uint32_t seed = 1;
  uint32_t trial = 0;
  uint32_t frame_number = 0;
  uint32_t sample_number = 0;
  StampNs next_frame_sim = 0;
  StampNs last_frame_wall = 0;
  StampNs last_truth_wall = 0;
  bool truth_dirty = true;
  // Ground truth's handle_pixels_visible: a render of its own, so redone only when the objects
  // stand somewhere new (a reset, a push, a release), never while one is carried.
  std::vector<uint32_t> handle_pixels;
  bool handle_pixels_dirty = true;
  bool running = true;
  Executor::TimerId truth_timer = 0;

  Publisher<ids::RgbdFrame> rgbd;
  Publisher<ids::FingerRawCounts> counts;
  Publisher<ids::ArmState> arm_state;
  Publisher<ids::GripperState> gripper_state;
  Publisher<sensor_msgs::msg::JointState> joint_states;
  Publisher<tf2_msgs::msg::TFMessage> tf;
  Publisher<ids::SimGroundTruth> ground_truth;
  Subscription arm_command_sub, gripper_command_sub, sim_command_sub;

  Impl(ServiceContext& ctx, const pb::RobotSimConfig& cfg) : context(ctx), config(cfg) {}

  double period() const { return 1.0 / config.sensor_rate(); }

  // A seed of nullopt takes the scene file's own.
  void load_scene(const std::string& path, std::optional<uint32_t> requested_seed) {
    scene_file = load_scene_file(path);
    const uint32_t trial_seed = requested_seed ? *requested_seed : scene_file.scene->seed();
    World world = build_world(scene_file, trial_seed, meshes);
    if (!sim) {
      sim = std::make_unique<Simulation>(std::move(world), wall_now_ns());
    } else {
      sim->reset(std::move(world));
    }
    seed = trial_seed;
    ++trial;
    next_frame_sim = sim->now();
    truth_dirty = true;
    handle_pixels_dirty = true;
    PF_LOG(Info) << "scene '" << sim->world().scene_name << "' seed " << seed << " (trial " << trial
                 << "): " << sim->world().objects.size() << " objects";
  }

  // ---------------------------------------------------------------------------- commands
  void on_arm_command(const ids::ArmCommand& command) {
    // A malformed pose is rejected like any other bad command: the state says so.
    ArmCommandInput input;
    input.id = command.command_id();
    if (!msgs::is_valid(command.target_tool_pose())) {
      context.diagnostics.count("malformed/" + config.topics().arm_command());
      PF_LOG_THROTTLED(Warn, 2.0) << "arm command " << command.command_id() << " has an invalid pose; rejected";
      input.X_BaseTool_target.matrix().setConstant(std::nan(""));
    } else {
      input.X_BaseTool_target = msgs::to_eigen(command.target_tool_pose());
    }
    input.linear_speed = command.max_linear_speed();
    input.angular_speed = command.max_angular_speed();
    input.stop_on_contact = command.stop_on_contact();
    sim->command_arm(input);
    context.diagnostics.count("commands/arm");
    if (sim->arm_state().last_command == command.command_id() && sim->arm_state().last_result == ArmResult::kRejected) {
      context.diagnostics.count("commands/arm_rejected");
      publish_states();  // the caller learns at once
    }
    wake();
  }

  void on_gripper_command(const ids::GripperCommand& command) {
    GripperCommandInput input;
    input.id = command.command_id();
    input.width = command.width();
    input.speed = command.max_speed();
    input.stop_on_contact = command.stop_on_contact();
    sim->command_gripper(input);
    context.diagnostics.count("commands/gripper");
    if (sim->gripper_state().last_command == command.command_id() &&
        sim->gripper_state().last_result == GripperResult::kRejected) {
      context.diagnostics.count("commands/gripper_rejected");
      publish_states();
    }
    wake();
  }

  void on_sim_command(const ids::SimCommand& command) {
    if (command.command() != ids::SimCommand_Constants::RESET_SCENE) {
      context.diagnostics.count("malformed/" + config.topics().command());
      PF_LOG_THROTTLED(Warn, 2.0) << "unknown sim command " << static_cast<int>(command.command()) << "; ignored";
      return;
    }
    std::string path = scene_file.path;
    if (!command.scene().empty()) {
      path = resolve_path(scene_dir, command.scene().find('/') == std::string::npos &&
                                             command.scene().find(".textproto") == std::string::npos
                                         ? command.scene() + ".textproto"
                                         : command.scene());
    }
    try {
      load_scene(path, command.seed());
      context.diagnostics.count("resets");
    } catch (const std::exception& error) {
      // The old scene stays: a bad reset request must not take the robot away.
      context.diagnostics.count("resets_failed");
      PF_LOG(Error) << "cannot reset to scene " << path << " seed " << command.seed() << ": " << error.what();
    }
    publish_states();
    publish_ground_truth();
  }

  // ---------------------------------------------------------------------------- streams
  void publish_states() {
    const ArmStateSnapshot a = sim->arm_state();
    ids::ArmState arm;
    arm.header(msgs::make_header(a.stamp, "base"));
    arm.status(to_msg(a.status));
    arm.tool_pose(msgs::to_pose(a.X_BaseTool));
    arm.wrist_pose(msgs::to_pose(a.X_BaseWrist));
    arm.tool_linear_velocity(msgs::to_vector3(a.velocity));
    arm.active_command_id(a.active_command);
    arm.last_command_id(a.last_command);
    arm.last_result(to_msg(a.last_result));
    arm.fault_message(a.fault_message);
    arm_state.publish(arm);
    const GripperStateSnapshot g = sim->gripper_state();
    ids::GripperState gripper;
    gripper.header(msgs::make_header(g.stamp, "base"));
    gripper.width(g.width);
    gripper.moving(g.moving);
    gripper.in_contact(g.in_contact);
    gripper.active_command_id(g.active_command);
    gripper.last_command_id(g.last_command);
    gripper.last_result(to_msg(g.last_result));
    gripper_state.publish(gripper);
  }

  void publish_sample() {
    const auto values = sim->sample_fingers();
    ids::FingerRawCounts msg;
    msg.header(msgs::make_header(sim->now(), "base"));
    msg.sequence_number(++sample_number);
    for (int i = 0; i < robot::kSensorCount; ++i) msg.counts()[i] = values[i];
    counts.publish(msg);
    publish_states();
    if (sample_number % 5 == 0) publish_robot_frames();
  }

  void publish_robot_frames() {
    const ArmStateSnapshot a = sim->arm_state();
    const double half = 0.5 * sim->gripper_state().width;
    sensor_msgs::msg::JointState joints;
    joints.header(msgs::make_header(a.stamp, "base"));
    joints.name({"left_finger", "right_finger"});
    joints.position({half, half});
    joint_states.publish(joints);
    tf2_msgs::msg::TFMessage frames;
    frames.transforms().push_back(msgs::to_transform_stamped(a.X_BaseWrist, a.stamp, "base", "wrist"));
    frames.transforms().push_back(msgs::to_transform_stamped(a.X_BaseTool, a.stamp, "base", "tool"));
    tf.publish(frames);
  }

  void maybe_render() {
    if (!config.camera_enabled() || sim->now() < next_frame_sim) return;
    const StampNs wall = steady_now_ns();
    const StampNs min_wall_gap = from_seconds(1.0 / config.max_camera_fps_wall());
    if (config.time_mode() == pb::RobotSimConfig::FAST && wall - last_frame_wall < min_wall_gap) {
      return;  // rendering is paced by the wall clock in FAST mode; the frame comes a bit later
    }
    last_frame_wall = wall;
    next_frame_sim = sim->now() + from_seconds(1.0 / sim->world().camera_fps);
    if (rgbd.matched_subscribers() == 0) {
      context.diagnostics.count("frames/not_rendered_no_subscriber");
      return;
    }
    std::vector<uint16_t> depth;
    std::vector<uint8_t> rgb;
    sim->render_frame(mix(seed, ++frame_number), &depth, &rgb);
    const auto& k = sim->world().intrinsics;
    const std::string frame_id = "camera_color_optical_frame";
    ids::RgbdFrame frame;
    frame.header(msgs::make_header(sim->now(), frame_id));
    frame.sequence_number(frame_number);
    sensor_msgs::msg::Image& color = frame.color();
    color.header(frame.header());
    color.width(static_cast<uint32_t>(k.width));
    color.height(static_cast<uint32_t>(k.height));
    color.encoding("rgb8");
    color.step(static_cast<uint32_t>(3 * k.width));
    color.data(std::move(rgb));
    sensor_msgs::msg::Image& d = frame.depth();
    d.header(frame.header());
    d.width(static_cast<uint32_t>(k.width));
    d.height(static_cast<uint32_t>(k.height));
    d.encoding("16UC1");
    d.is_bigendian(0);
    d.step(static_cast<uint32_t>(2 * k.width));
    d.data().resize(depth.size() * 2);
    std::memcpy(d.data().data(), depth.data(), d.data().size());  // little-endian host
    frame.camera_info(camera_info(k, sim->now(), frame_id));
    rgbd.publish(frame);
    context.diagnostics.count("frames/rendered");
  }

  bool carrying() const {
    for (size_t i = 0; i < sim->world().objects.size(); ++i) {
      if (sim->grasped(i)) return true;
    }
    return false;
  }

  void publish_ground_truth() {
    if (handle_pixels.size() != sim->world().objects.size() || (handle_pixels_dirty && !carrying())) {
      handle_pixels = sim->handle_pixels_visible();
      handle_pixels_dirty = false;
    }
    const World& world = sim->world();
    ids::SimGroundTruth truth;
    truth.header(msgs::make_header(sim->now(), "base"));
    truth.scene(world.scene_name);
    truth.seed(seed);
    truth.trial(trial);
    for (size_t i = 0; i < world.objects.size(); ++i) {
      const SimObject& o = world.objects[i];
      ids::ObjectTruth object;
      object.id(o.id);
      object.type(o.label.empty() ? o.type : o.label);
      object.pose(msgs::to_pose(o.X_BaseObject));
      object.centroid(msgs::to_point(o.centroid_in_base()));
      object.disturbed(sim->disturbed(i));
      object.displacement(o.displacement());
      object.grasped(sim->grasped(i));
      object.has_handle(o.handle.found);
      object.handle_center(
          msgs::to_point(o.handle.found ? Vector3(o.X_BaseObject * o.handle.center()) : Vector3::Zero()));
      object.handle_pixels_visible(handle_pixels[i]);
      const auto [lo, hi] = o.mesh->bounds();
      object.extent(msgs::to_vector3(Vector3((hi - lo).cast<double>())));
      object.centroid_arm(msgs::to_point(centroid_in_arm_frame(world, o)));
      truth.objects().push_back(object);
    }
    truth.camera_pose(msgs::to_pose(world.X_BaseCamera));
    truth.tag_mount_true(msgs::to_pose(world.tag.X_WristTag_true));
    truth.tag_mount_nominal(msgs::to_pose(world.tag.X_WristTag_nominal));
    truth.collisions(sim->collisions());
    ground_truth.publish(truth);
    truth_dirty = false;
    last_truth_wall = steady_now_ns();
  }

  // ---------------------------------------------------------------------------- the loop
  // One tick is one sensor period of simulated time. In FAST mode, ticks follow each other at
  // once while something moves; otherwise they are paced by the wall clock.
  bool tick_scheduled = false;

  void wake() {
    // A command arrived: in FAST mode start stepping now instead of waiting for the next paced tick.
    if (config.time_mode() == pb::RobotSimConfig::FAST && !tick_scheduled) schedule(0.0);
  }

  void schedule(double delay_s) {
    tick_scheduled = true;
    if (delay_s <= 0) {
      context.executor.post([this] { tick(); });
    } else {
      context.executor.after(std::chrono::nanoseconds(from_seconds(delay_s)), [this] { tick(); });
    }
  }

  void tick() {
    tick_scheduled = false;
    if (!running) return;
    const double dt = config.physics_step();
    const int steps = std::max(1, static_cast<int>(std::lround(period() / dt)));
    if (sim->in_motion()) {
      for (int k = 0; k < steps; ++k) {
        const StepEvents events = sim->step(dt);
        if (events.objects_moved) truth_dirty = handle_pixels_dirty = true;
        if (events.arm_finished || events.gripper_finished) {
          // "and on every completed motion": state and a board sample at the moment it ends.
          publish_sample();
          if (!sim->in_motion()) {
            sim->advance_idle(from_seconds((steps - 1 - k) * dt));
            break;
          }
        }
      }
    } else {
      sim->advance_idle(from_seconds(steps * dt));
    }
    publish_sample();
    maybe_render();
    if (truth_dirty || steady_now_ns() - last_truth_wall > from_seconds(1.0 / config.ground_truth_rate())) {
      publish_ground_truth();
    }
    const bool fast = config.time_mode() == pb::RobotSimConfig::FAST && sim->in_motion();
    schedule(fast ? 0.0 : period());
  }
};

SimService::SimService(ServiceContext& context, const pb::RobotSimConfig& config)
    : impl_(std::make_unique<Impl>(context, config)) {
  Impl& s = *impl_;
  const std::string scene_path = resolve_path(directory_of(context.config_path), config.scene());
  s.scene_dir = directory_of(scene_path);
  // A bad scene throws ConfigError naming the scene file, line and field: run_service exits 2.
  s.load_scene(scene_path, config.has_seed() ? std::optional<uint32_t>(config.seed()) : std::nullopt);
  sim_ = s.sim.get();
  const auto& t = config.topics();
  s.rgbd = context.node.advertise<ids::RgbdFrame>(t.rgbd(), qos::kSensorLarge);
  s.counts = context.node.advertise<ids::FingerRawCounts>(t.finger_counts(), qos::kState);
  s.arm_state = context.node.advertise<ids::ArmState>(t.arm_state(), qos::kState);
  s.gripper_state = context.node.advertise<ids::GripperState>(t.gripper_state(), qos::kState);
  s.joint_states = context.node.advertise<sensor_msgs::msg::JointState>(t.joint_states(), qos::kSensor);
  s.tf = context.node.advertise<tf2_msgs::msg::TFMessage>(t.tf(), qos::kSensor);
  s.ground_truth = context.node.advertise<ids::SimGroundTruth>(t.ground_truth(), qos::kLatched);
  s.arm_command_sub = context.node.subscribe<ids::ArmCommand>(
      t.arm_command(), qos::kCommand, [&s](const ids::ArmCommand& c) { s.on_arm_command(c); }, SubscribeOptions{64});
  s.gripper_command_sub = context.node.subscribe<ids::GripperCommand>(
      t.gripper_command(), qos::kCommand, [&s](const ids::GripperCommand& c) { s.on_gripper_command(c); },
      SubscribeOptions{64});
  s.sim_command_sub = context.node.subscribe<ids::SimCommand>(
      t.command(), qos::kCommand, [&s](const ids::SimCommand& c) { s.on_sim_command(c); }, SubscribeOptions{16});
  s.publish_ground_truth();
  s.schedule(s.period());
}

SimService::~SimService() { impl_->running = false; }

}  // namespace proxfusion::sim
