#pragma once
// The part of main() every service shares:
//
//   int main(int argc, char** argv) {
//     proxfusion::pb::PerceptionConfig config;
//     return proxfusion::run_service(argc, argv, "perception", &config,
//         [&](proxfusion::ServiceContext& context) {
//           return std::make_shared<PerceptionAdapter>(context, config);
//         });
//   }
//
// run_service: blocks SIGINT/SIGTERM (clean stop), parses `--config FILE [--override FILE]...
// [--log-level L]`, loads and
// validates the config (exit 2 naming file, line and field), creates the DDS node from the config's
// `service.dds` settings and the environment overrides (exit 3 on failure), starts the diagnostics
// heartbeat, builds the service (exit 4 if that throws), spins the executor on this thread until
// a stop signal, publishes a last STOPPING heartbeat and returns 0. With `service.replication`
// ACTIVE_STANDBY (or PROXFUSION_REPLICATION=active_standby) the service is built only once this
// replica is elected active (transport/leadership.h); until then it heartbeats as a standby.
//
// The config message must have a field `service` of type proxfusion.pb.ServiceSettings.
#include <functional>
#include <memory>
#include <string>

#include "proxfusion/common/config.h"
#include "proxfusion/common/diagnostics.h"
#include "proxfusion/common/executor.h"
#include "proxfusion/topics.h"
#include "proxfusion/transport/node.h"

namespace google::protobuf {
class Message;
}

namespace proxfusion {

class Leadership;

struct ServiceContext {
  std::string service;   ///< e.g. "perception"
  std::string instance;  ///< from the config, e.g. "cam0"
  std::string config_path;
  Executor& executor;
  Diagnostics& diagnostics;
  Node& node;
  const ConfigFile& config_file;  ///< for service-specific checks: config_file.fail("field", "why")
  /// What run_service returns once the executor stops (0 unless the service says otherwise).
  int exit_code = 0;
  /// SHARED_STREAM replication: the group of replicas sharing the input (members(), slot() of
  /// its election(), on the executor thread); null otherwise.
  const Leadership* replicas = nullptr;
  /// ACTIVE_STANDBY replication: true once this replica was elected active (the service is
  /// built only then); false with SINGLE and SHARED_STREAM.
  bool elected = false;
  /// ACTIVE_STANDBY replication: the replica this one took over from when it became active
  /// (LeaderElection::predecessor()); "" when it heard no active replica before it claimed, and
  /// without replication.
  std::string predecessor{};
  /// This process's replica name (replica_name(), "<host>/<pid>-<random>"), in every mode.
  std::string replica{};
};

using ServiceFactory = std::function<std::shared_ptr<void>(ServiceContext& context)>;

int run_service(int argc, char** argv, const std::string& service, google::protobuf::Message* config,
                const ServiceFactory& make_service);

/// Publishes ServiceDiagnostics for `diagnostics` on rt/proxfusion/diagnostics every period.
class Heartbeat {
 public:
  Heartbeat(Node& node, std::string service, std::string instance, double period_s);
  ~Heartbeat();
  void publish_now();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Topic of the heartbeats.
inline constexpr const char* kDiagnosticsTopic = topics::kDiagnostics;

}  // namespace proxfusion
