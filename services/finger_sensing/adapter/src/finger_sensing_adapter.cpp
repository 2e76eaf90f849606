#include "proxfusion/finger_sensing/finger_sensing_adapter.h"

#include <sys/stat.h>

#include "proxfusion/common/config.h"
#include "proxfusion/common/filesystem.h"
#include "proxfusion/common/log.h"
#include "proxfusion/finger_sensing/convert.h"
#include "proxfusion/finger_sensing/serial_link.h"
#include "proxfusion/finger_sensing/sim_link.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/transport/qos.h"
#include "proxfusion/transport/service_main.h"

namespace proxfusion::finger_sensing {

namespace {

ProcessorSettings processor_settings(const pb::FingerSensingConfig& config) {
  ProcessorSettings settings;
  settings.geometry = robot::from_proto(config.gripper());
  settings.contact = contact_settings(config.contact());
  settings.contact_enabled = config.contact().enabled();
  return settings;
}

namespace scan_action = proxfusion_msgs::msg::ProximityScanRequest_Constants;
namespace calibration_action = proxfusion_msgs::msg::FingerCalibrationRequest_Constants;

}  // namespace

FingerSensingAdapter::FingerSensingAdapter(Node& node, const pb::FingerSensingConfig& config,
                                           const FingerCalibration& calibration, std::string calibration_state_path)
    : node_(node),
      config_(config),
      calibration_state_path_(std::move(calibration_state_path)),
      pairer_(pairing_settings(config.pairing()), [this](const PairedSample& sample) { on_paired(sample); }),
      processor_(processor_settings(config), calibration),
      scan_(config.scan().max_points()) {
  const pb::FingerSensingTopics& topics = config_.topics();
  Diagnostics& diagnostics = node_.diagnostics();
  for (const std::string& topic :
       {topics.arm_state(), topics.gripper_state(), topics.scan_request(), topics.calibration_request()}) {
    diagnostics.counter("malformed/" + topic);
  }
  for (const char* name :
       {"unpaired/before_history", "unpaired/gap", "unpaired/timeout", "unpaired/overflow", "out_of_order/samples",
        "out_of_order/states", "states/published", "contacts/detected", "contacts/released", "scan/dropped_points",
        "requests/rejected", "calibration/base_measurements", "calibration/persist_failures"}) {
    diagnostics.counter(name);
  }

  state_pub_ = node_.advertise<proxfusion_msgs::msg::FingerState>(topics.finger_state(), qos::kState);
  points_pub_ = node_.advertise<sensor_msgs::msg::PointCloud2>(topics.proximity_points(), qos::kSensor);
  scan_reply_pub_ = node_.advertise<proxfusion_msgs::msg::ProximityScanReply>(topics.scan_reply(), qos::kLatchedLarge);
  calibration_reply_pub_ =
      node_.advertise<proxfusion_msgs::msg::FingerCalibrationReply>(topics.calibration_reply(), qos::kCommand);

  // States come in bursts from a simulator in fast mode, like the counts: same deep mailbox.
  const SubscribeOptions deep{config_.sim().queue_depth()};
  arm_sub_ = node_.subscribe<proxfusion_msgs::msg::ArmState>(
      topics.arm_state(), qos::kState, [this](const proxfusion_msgs::msg::ArmState& msg) { on_arm(msg); }, deep);
  gripper_sub_ = node_.subscribe<proxfusion_msgs::msg::GripperState>(
      topics.gripper_state(), qos::kState, [this](const proxfusion_msgs::msg::GripperState& msg) { on_gripper(msg); },
      deep);
  scan_sub_ = node_.subscribe<proxfusion_msgs::msg::ProximityScanRequest>(
      topics.scan_request(), qos::kCommand,
      [this](const proxfusion_msgs::msg::ProximityScanRequest& msg) { on_scan_request(msg); });
  calibration_sub_ = node_.subscribe<proxfusion_msgs::msg::FingerCalibrationRequest>(
      topics.calibration_request(), qos::kCommand,
      [this](const proxfusion_msgs::msg::FingerCalibrationRequest& msg) { on_calibration_request(msg); });

  SampleHandler handler = [this](const RawSample& sample) { on_raw_sample(sample); };
  if (config_.link() == pb::FingerSensingConfig::SERIAL) {
    link_ = std::make_unique<SerialLink>(serial_settings(config_.serial()), node_.executor(), diagnostics, handler);
  } else {
    link_ = std::make_unique<SimLink>(node_, topics.sim_counts(), config_.sim().queue_depth(), handler);
  }
  PF_LOG(Info) << "link: " << link_->describe() << "; calibration surface '" << calibration.surface << "'"
               << (calibration_state_path_.empty() ? "" : ", base values persisted to " + calibration_state_path_);
}

FingerSensingAdapter::~FingerSensingAdapter() {
  link_.reset();  // stops a serial reader thread before the rest goes
  if (base_timer_) node_.executor().cancel(base_timer_);
}

void FingerSensingAdapter::on_raw_sample(const RawSample& sample) {
  if (base_.active()) {
    if (const std::optional<BaseResult> result = base_.add(sample.counts)) finish_base_measurement(*result);
  }
  pairer_.add_sample(sample, steady_now_ns());
  sync_pairing_counters();
}

void FingerSensingAdapter::on_arm(const proxfusion_msgs::msg::ArmState& msg) {
  StampNs stamp = 0;
  Isometry3 X_BaseTool;
  const std::string problem = to_arm_pose(msg, &stamp, &X_BaseTool);
  if (!problem.empty()) {
    node_.diagnostics().count("malformed/" + config_.topics().arm_state());
    PF_LOG_THROTTLED(Warn, 5.0) << "dropped a malformed arm state: " << problem;
    return;
  }
  pairer_.add_arm(stamp, X_BaseTool, steady_now_ns());
  sync_pairing_counters();
}

void FingerSensingAdapter::on_gripper(const proxfusion_msgs::msg::GripperState& msg) {
  StampNs stamp = 0;
  double width = 0.0;
  const std::string problem = to_gripper_width(msg, &stamp, &width);
  if (!problem.empty()) {
    node_.diagnostics().count("malformed/" + config_.topics().gripper_state());
    PF_LOG_THROTTLED(Warn, 5.0) << "dropped a malformed gripper state: " << problem;
    return;
  }
  pairer_.add_gripper(stamp, width, steady_now_ns());
  sync_pairing_counters();
}

void FingerSensingAdapter::sync_pairing_counters() {
  const PairingStats& now = pairer_.stats();
  Diagnostics& diagnostics = node_.diagnostics();
  const auto sync = [&](const char* name, uint64_t current, uint64_t* seen) {
    if (current == *seen) return;
    diagnostics.count(name, current - *seen);
    *seen = current;
  };
  const uint64_t unpaired_before = synced_.unpaired();
  sync("unpaired/before_history", now.before_history, &synced_.before_history);
  sync("unpaired/gap", now.gap, &synced_.gap);
  sync("unpaired/timeout", now.timeout, &synced_.timeout);
  sync("unpaired/overflow", now.overflow, &synced_.overflow);
  sync("out_of_order/samples", now.out_of_order_samples, &synced_.out_of_order_samples);
  sync("out_of_order/states", now.out_of_order_states, &synced_.out_of_order_states);
  if (synced_.unpaired() != unpaired_before) {
    PF_LOG_THROTTLED(Warn, 5.0) << "dropped a sample that cannot be paired with the arm and gripper state ("
                                << pairer_.last_unpaired_reason() << ")";
  }
}

void FingerSensingAdapter::on_paired(const PairedSample& sample) {
  processor_.process(sample, &reading_);
  last_stamp_ = reading_.stamp;
  for (int i = 0; i < kSensors; ++i) {
    if (reading_.change[i] == ContactChange::kContact) node_.diagnostics().count("contacts/detected");
    if (reading_.change[i] == ContactChange::kRelease) node_.diagnostics().count("contacts/released");
  }
  proxfusion_msgs::msg::FingerState state;
  to_finger_state(reading_, &state);
  state_pub_.publish(state);
  node_.diagnostics().count("states/published");

  if (points_pub_.matched_subscribers() > 0) {
    // Published even when empty, so that a viewer clears what is no longer seen.
    points_.clear();
    append_proximity_points(reading_, &points_);
    points_pub_.publish(to_point_cloud(points_, reading_.stamp));
  }
  if (const size_t dropped = scan_.add(reading_)) {
    node_.diagnostics().count("scan/dropped_points", dropped);
    PF_LOG_THROTTLED(Warn, 5.0) << "scan '" << scan_.id() << "' is full (" << config_.scan().max_points()
                                << " points); dropping new points";
  }
}

void FingerSensingAdapter::on_scan_request(const proxfusion_msgs::msg::ProximityScanRequest& request) {
  proxfusion_msgs::msg::ProximityScanReply reply;
  reply.request_id(request.request_id());
  reply.scan_id(request.scan_id());
  const auto reject = [&](const std::string& why) {
    node_.diagnostics().count("requests/rejected");
    PF_LOG_THROTTLED(Warn, 5.0) << "rejected scan request '" << request.request_id() << "': " << why;
    reply.ok(false);
    reply.message(why);
    reply.active(scan_.active());
    reply.cloud(to_point_cloud({}, last_stamp_));
    scan_reply_pub_.publish(reply);
  };
  // STOP and FETCH name the scan they mean, or leave it empty for the current one.
  const bool names_other = !request.scan_id().empty() && request.scan_id() != scan_.id();
  switch (request.action()) {
    case scan_action::START:
      if (request.scan_id().empty()) return reject("START needs a scan_id");
      scan_.start(request.scan_id());
      reply.message("started");
      break;
    case scan_action::STOP:
      if (!scan_.exists() || names_other) return reject("no scan '" + request.scan_id() + "'");
      scan_.stop();
      reply.message("stopped");
      break;
    case scan_action::FETCH:
      if (!scan_.exists() || names_other) return reject("no scan '" + request.scan_id() + "'");
      reply.message(scan_.active() ? "accumulating" : "stopped");
      break;
    default:
      node_.diagnostics().count("malformed/" + config_.topics().scan_request());
      return reject("unknown action " + std::to_string(request.action()));
  }
  reply.ok(true);
  reply.scan_id(scan_.id());
  reply.active(scan_.active());
  reply.sample_count(scan_.sample_count());
  // Only FETCH carries the cloud; START and STOP replies stay small.
  reply.cloud(to_point_cloud(request.action() == scan_action::FETCH ? scan_.points() : std::vector<ProximityPoint>{},
                             last_stamp_));
  scan_reply_pub_.publish(reply);
}

void FingerSensingAdapter::on_calibration_request(const proxfusion_msgs::msg::FingerCalibrationRequest& request) {
  const auto reject = [&](const std::string& why) {
    node_.diagnostics().count("requests/rejected");
    PF_LOG_THROTTLED(Warn, 5.0) << "rejected calibration request '" << request.request_id() << "': " << why;
    reply_calibration(request.request_id(), false, why);
  };
  if (request.action() != calibration_action::MEASURE_BASE) {
    node_.diagnostics().count("malformed/" + config_.topics().calibration_request());
    return reject("unknown action " + std::to_string(request.action()));
  }
  if (base_.active()) return reject("busy: measuring for request '" + base_request_id_ + "'");
  const uint32_t samples = request.samples() == 0 ? config_.base_measurement().default_samples() : request.samples();
  if (samples > config_.base_measurement().max_samples()) {
    return reject("samples " + std::to_string(samples) + " above the limit " +
                  std::to_string(config_.base_measurement().max_samples()));
  }
  std::array<bool, kSensors> sensors{};
  bool any = false;
  for (int i = 0; i < kSensors; ++i) any = (sensors[i] = request.sensors()[i]) || any;
  if (!any) return reject("no sensor selected");

  base_.start(samples, sensors);
  base_request_id_ = request.request_id();
  const uint64_t generation = ++base_generation_;
  PF_LOG(Info) << "measuring base values from " << samples << " readings (request '" << base_request_id_ << "')";
  // The link may be silent (no simulator, board unplugged): give up after the timeout.
  base_timer_ = node_.executor().after(
      std::chrono::nanoseconds(from_seconds(config_.base_measurement().timeout_s())), [this, generation] {
        base_timer_ = 0;
        if (!base_.active() || generation != base_generation_) return;
        base_.cancel();
        node_.diagnostics().count("requests/rejected");
        PF_LOG(Warn) << "base measurement '" << base_request_id_ << "' timed out";
        reply_calibration(base_request_id_, false, "timed out: the link delivered too few readings");
      });
}

void FingerSensingAdapter::finish_base_measurement(const BaseResult& result) {
  if (base_timer_) {
    node_.executor().cancel(base_timer_);
    base_timer_ = 0;
  }
  if (!result.ok) {
    node_.diagnostics().count("requests/rejected");
    PF_LOG(Warn) << "base measurement '" << base_request_id_ << "' refused: " << result.message;
    reply_calibration(base_request_id_, false, result.message, result.spread);
    return;
  }
  const pb::FingerBaseMeasurement& settings = config_.base_measurement();
  const FingerCalibration updated =
      apply_base(processor_.calibration(), result, settings.noise_floor_sigmas(), settings.min_noise_floor());
  processor_.set_calibration(updated);
  node_.diagnostics().count("calibration/base_measurements");
  std::string message = "measured";
  if (!calibration_state_path_.empty()) {
    try {
      save_calibration_file(updated, calibration_state_path_,
                            {kCalibrationFileHeader, "# Written by finger_sensing: base values measured by request '" +
                                                         base_request_id_ + "'."});
      message += "; saved to " + calibration_state_path_;
    } catch (const std::exception& error) {
      // The values are in use; only their persistence failed. Say so and carry on.
      node_.diagnostics().count("calibration/persist_failures");
      PF_LOG(Error) << "cannot persist the calibration: " << error.what();
      message += "; NOT saved: " + std::string(error.what());
    }
  }
  PF_LOG(Info) << "base values updated (request '" << base_request_id_ << "')";
  reply_calibration(base_request_id_, true, message, result.spread);
}

void FingerSensingAdapter::reply_calibration(const std::string& request_id, bool ok, const std::string& message,
                                             const std::array<double, kSensors>& spread) {
  proxfusion_msgs::msg::FingerCalibrationReply reply;
  reply.request_id(request_id);
  reply.ok(ok);
  reply.message(message);
  for (int i = 0; i < kSensors; ++i) {
    reply.base()[i] = processor_.calibration().sensors[i].c;
    reply.spread()[i] = spread[i];
  }
  calibration_reply_pub_.publish(reply);
}

std::shared_ptr<FingerSensingAdapter> make_finger_sensing(ServiceContext& context,
                                                          const pb::FingerSensingConfig& config) {
  const ConfigFile& file = context.config_file;
  if (config.link() == pb::FingerSensingConfig::SERIAL) {
    if (config.serial().device().empty()) file.fail("serial.device", "required when link is SERIAL");
    if (!is_supported_baud(config.serial().baud())) {
      file.fail("serial.baud", "not a termios rate (1200, 2400, ... 115200, 230400, ... 4000000)");
    }
  }
  if (config.pairing().history_s() <= config.pairing().max_wait_s()) {
    file.fail("pairing.history_s", "must exceed pairing.max_wait_s");
  }
  const std::string dir = directory_of(context.config_path);
  // PROXFUSION_FINGER_CALIBRATION (a path from the working directory) replaces the config's file:
  // the main job's switch to another object's calibration (tools/demo.sh --finger-calibration).
  const std::string from_environment = env_or("PROXFUSION_FINGER_CALIBRATION", "");
  const std::string shipped =
      from_environment.empty() ? resolve_path(dir, config.calibration_file()) : from_environment;
  const std::string state =
      config.calibration_state_file().empty() ? std::string() : resolve_path(dir, config.calibration_state_file());
  FingerCalibration calibration;
  struct stat info {};
  if (!state.empty() && stat(state.c_str(), &info) == 0) {
    try {
      calibration = load_calibration_file(state);
      PF_LOG(Info) << "calibration from the persisted state " << state;
    } catch (const std::exception& error) {
      // Our own file, damaged: the shipped constants still work; the base values are lost.
      context.diagnostics.count("calibration/state_unreadable");
      PF_LOG(Error) << "ignoring the persisted calibration: " << error.what() << "; using " << shipped;
      calibration = load_calibration_file(shipped);
    }
  } else {
    calibration = load_calibration_file(shipped);  // a ConfigError names the file, line and field
    PF_LOG(Info) << "calibration from " << shipped;
  }
  return std::make_shared<FingerSensingAdapter>(context.node, config, calibration, state);
}

}  // namespace proxfusion::finger_sensing
