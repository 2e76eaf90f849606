#include "proxfusion/transport/service_main.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>
#include <unistd.h>

#include <cstring>
#include <iostream>

#include "common.pb.h"
#include "proxfusion/common/log.h"
#include "proxfusion/common/stop_signal.h"
#include "proxfusion/common/time.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/transport/dds_node.h"
#include "proxfusion/transport/leadership.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion {

namespace gp = google::protobuf;

struct Heartbeat::Impl {
  Node& node;
  std::string service;
  std::string instance;
  Publisher<proxfusion_msgs::msg::ServiceDiagnostics> publisher;
  Executor::TimerId timer = 0;
  StampNs started_ns = steady_now_ns();
};

Heartbeat::Heartbeat(Node& node, std::string service, std::string instance, double period_s)
    : impl_(new Impl{node, std::move(service), std::move(instance), {}, 0, steady_now_ns()}) {
  impl_->publisher = node.advertise<proxfusion_msgs::msg::ServiceDiagnostics>(kDiagnosticsTopic, qos::kLatched);
  impl_->timer = node.executor().every(std::chrono::nanoseconds(from_seconds(period_s)), [this] { publish_now(); });
}

Heartbeat::~Heartbeat() { impl_->node.executor().cancel(impl_->timer); }

void Heartbeat::publish_now() {
  Diagnostics& diagnostics = impl_->node.diagnostics();
  proxfusion_msgs::msg::ServiceDiagnostics msg;
  msg.header(msgs::make_header(wall_now_ns(), ""));
  msg.instance(impl_->service + "/" + impl_->instance);
  msg.service(impl_->service);
  msg.health(static_cast<uint8_t>(diagnostics.health()));
  msg.message(diagnostics.message());
  msg.pid(static_cast<int32_t>(getpid()));
  msg.uptime(to_seconds(steady_now_ns() - impl_->started_ns));
  for (const auto& [name, value] : diagnostics.snapshot()) {
    proxfusion_msgs::msg::DiagnosticCounter counter;
    counter.name(name);
    counter.value(value);
    msg.counters().push_back(counter);
  }
  impl_->publisher.publish(msg);
}

namespace {

void print_usage(const std::string& service) {
  std::cerr << "usage: " << service
            << " --config FILE [--override FILE]... [--log-level debug|info|warn|error] [--print-config]\n"
               "  --override FILE  merges FILE over the config (a value given again replaces it)\n"
               "  --print-config   prints the effective config, defaults included, and exits\n";
}

const pb::ServiceSettings& service_settings(const gp::Message& config) {
  const gp::FieldDescriptor* field = config.GetDescriptor()->FindFieldByName("service");
  if (!field || field->message_type() != pb::ServiceSettings::descriptor()) {
    std::cerr << "internal error: config " << config.GetTypeName() << " has no 'service' field\n";
    std::abort();
  }
  return static_cast<const pb::ServiceSettings&>(config.GetReflection()->GetMessage(config, field));
}

}  // namespace

int run_service(int argc, char** argv, const std::string& service, gp::Message* config,
                const ServiceFactory& make_service) {
  StopSignal stop_signal;  // first: before any thread exists
  log::set_program_name(service);
  std::string config_path;
  std::vector<std::string> overrides;
  std::string log_level;
  bool print_config = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--config" && i + 1 < argc) {
      config_path = argv[++i];
    } else if (arg == "--override" && i + 1 < argc) {
      overrides.push_back(argv[++i]);
    } else if (arg == "--log-level" && i + 1 < argc) {
      log_level = argv[++i];
    } else if (arg == "--print-config") {
      print_config = true;
    } else if (arg == "--help" || arg == "-h") {
      print_usage(service);
      return 0;
    } else {
      std::cerr << service << ": unknown argument '" << arg << "'\n";
      print_usage(service);
      return 2;
    }
  }
  if (config_path.empty()) {
    print_usage(service);
    return 2;
  }

  std::unique_ptr<ConfigFile> config_file;
  try {
    config_file = std::make_unique<ConfigFile>(ConfigFile::load(config_path, config, overrides));
  } catch (const ConfigError& error) {
    std::cerr << service << ": invalid config: " << error.what() << "\n";
    return 2;
  }
  if (print_config) {
    std::string text;
    gp::TextFormat::PrintToString(*config, &text);
    std::cout << text;
    return 0;
  }
  const pb::ServiceSettings& settings = service_settings(*config);
  if (!log::set_level(log_level.empty() ? settings.log_level() : log_level)) {
    std::cerr << service << ": unknown log level '" << (log_level.empty() ? settings.log_level() : log_level) << "'\n";
    return 2;
  }
  log::set_program_name(service + "/" + settings.instance());

  Executor executor;
  Diagnostics diagnostics;
  stop_signal.on_stop([&executor] { executor.stop(); });

  std::unique_ptr<DdsNode> node;
  try {
    DdsOptions options;
    options.domain_id = settings.dds().domain_id();
    options.profiles_file = resolve_path(directory_of(config_path), settings.dds().profiles_file());
    options.participant_profile = settings.dds().participant_profile();
    options.participant_name = service + "/" + settings.instance();
    options = apply_dds_environment(options);
    node = std::make_unique<DdsNode>(options, executor, diagnostics);
    PF_LOG(Info) << "DDS domain " << options.domain_id << ", participant profile '" << options.participant_profile
                 << "' from " << options.profiles_file;
  } catch (const std::exception& error) {
    PF_LOG(Error) << "cannot start DDS: " << error.what();
    return 3;
  }

  // Services keep a reference to the context: it lives until they are destroyed, below.
  ServiceContext context{service, settings.instance(), config_path, executor, diagnostics, *node, *config_file, 0};
  std::shared_ptr<void> instance;
  // Builds the service; false (with the exit code set) when it cannot start.
  auto start_service = [&]() {
    try {
      instance = make_service(context);
    } catch (const ConfigError& error) {
      PF_LOG(Error) << "invalid config: " << error.what();
      context.exit_code = 2;
      return false;
    } catch (const std::exception& error) {
      PF_LOG(Error) << "cannot start: " << error.what();
      context.exit_code = 4;
      return false;
    }
    if (diagnostics.health() == Health::kStarting) diagnostics.set_health(Health::kOk);
    PF_LOG(Info) << "running (config " << config_path << ")";
    return true;
  };

  const auto mode = settings.replication().mode();
  std::string mode_name = mode == pb::ReplicationSettings::ACTIVE_STANDBY  ? "active_standby"
                          : mode == pb::ReplicationSettings::SHARED_STREAM ? "shared_stream"
                                                                           : "single";
  if (const char* env = std::getenv("PROXFUSION_REPLICATION"); env && *env) mode_name = env;
  if (mode_name != "single" && mode_name != "active_standby" && mode_name != "shared_stream") {
    PF_LOG(Error) << "PROXFUSION_REPLICATION must be single, active_standby or shared_stream, is '" << mode_name << "'";
    return 2;
  }
  if (mode_name != "single" && settings.replication().lease_s() < 3 * settings.replication().announce_period_s()) {
    PF_LOG(Error) << "invalid config: replication.lease_s (" << settings.replication().lease_s()
                  << " s) must be at least 3 announce periods (" << settings.replication().announce_period_s() << " s)";
    return 2;
  }
  const std::string group = service + "/" + settings.instance();
  // "<host>/<pid>-<random>"; the part after the host names this replica's own heartbeat instance
  // (in containers every service is pid 1, so the pid alone would be one name for all replicas).
  const std::string replica = replica_name();
  const std::string replica_suffix = replica.substr(replica.rfind('/') + 1);
  context.replica = replica;
  std::unique_ptr<Heartbeat> heartbeat;
  std::unique_ptr<Leadership> leadership;
  if (mode_name == "single") {
    heartbeat = std::make_unique<Heartbeat>(*node, service, settings.instance(), settings.heartbeat_period_s());
    if (!start_service()) return context.exit_code;
    heartbeat->publish_now();
  } else if (mode_name == "shared_stream") {
    // Every replica acts on its share: each heartbeats under an instance of its own.
    heartbeat = std::make_unique<Heartbeat>(*node, service, settings.instance() + ".replica-" + replica_suffix,
                                            settings.heartbeat_period_s());
    Leadership::Options options;
    options.group = group;
    options.replica = replica;
    options.election.lease_s = settings.replication().lease_s();
    options.election.announce_period_s = settings.replication().announce_period_s();
    options.elect = false;
    leadership = std::make_unique<Leadership>(*node, options);
    context.replicas = leadership.get();
    PF_LOG(Info) << group << ": replica " << options.replica << " shares the input with the group's other replicas";
    if (!start_service()) return context.exit_code;
    heartbeat->publish_now();
  } else {
    const auto& replication = settings.replication();
    // A standby's heartbeat has an instance of its own ("<instance>.standby-<pid>-<random>"):
    // clients watch the service instance's heartbeat for a new pid or an uptime that starts over
    // to resend their goals (goal_protocol.h), which is what a handover must look like to them,
    // and a standby must not look like a restart.
    heartbeat = std::make_unique<Heartbeat>(*node, service, settings.instance() + ".standby-" + replica_suffix,
                                            settings.heartbeat_period_s());
    Leadership::Options options;
    options.group = group;
    options.replica = replica;
    options.election.lease_s = replication.lease_s();
    options.election.claim_after_s = replication.claim_after_s();
    options.election.announce_period_s = replication.announce_period_s();
    leadership = std::make_unique<Leadership>(*node, options);
    diagnostics.set_health(Health::kOk, "standby: no active replica heard yet");
    PF_LOG(Info) << group << ": replica " << options.replica << " waits as a standby (lease "
                 << options.election.lease_s << " s, claims after " << options.election.claim_after_s << " s)";
    // The standby's heartbeat names the replica it takes for the active one.
    const auto standby_timer = executor.every(std::chrono::seconds(1), [&] {
      if (leadership->active()) return;
      const std::string leader = leadership->leader();
      diagnostics.set_health(Health::kOk,
                             leader.empty() ? "standby: no active replica heard yet" : "standby; active: " + leader);
    });
    leadership->on_change([&, standby_timer](bool active) {
      if (!active) {
        // Two replicas became active before they heard each other, and this one ranks second:
        // it stops acting by exiting (its restart policy brings it back as a standby).
        PF_LOG(Error) << group << ": another replica is active and ranks first; exiting (75) to restart as a standby";
        context.exit_code = 75;
        // No last heartbeat under the service instance's name: that one belongs to the replica
        // that acts now (a STOPPING from this pid would look like its restart to goal clients).
        heartbeat.reset();
        executor.stop();
        return;
      }
      executor.cancel(standby_timer);
      heartbeat.reset();
      diagnostics.set_health(Health::kStarting, "taking over as the active replica");
      context.elected = true;
      context.predecessor = leadership->election().predecessor();
      heartbeat = std::make_unique<Heartbeat>(*node, service, settings.instance(), settings.heartbeat_period_s());
      if (!start_service()) {
        executor.stop();
        return;
      }
      heartbeat->publish_now();
    });
  }

  executor.spin();

  PF_LOG(Info) << "stopping (signal " << stop_signal.signal_number() << ")";
  diagnostics.set_health(Health::kStopping, "stopping");
  // The executor is stopped; publish the last heartbeat directly.
  if (heartbeat) heartbeat->publish_now();
  instance.reset();
  // After the service is gone (nothing of it writes any more): a standby may take over at once.
  if (leadership) leadership->leave();
  return context.exit_code;
}

}  // namespace proxfusion
