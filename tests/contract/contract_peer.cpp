// contract_peer: a real service process for the contract tests. For every IDL type it echoes
// each sample received on <prefix>/<type> back on <prefix>/<type>/echo. Images and point clouds
// are checked first: a malformed one is dropped and counted as "malformed/<topic>", as every
// service does with bad input.
#include <memory>
#include <vector>

#include "contract_peer.pb.h"
#include "proxfusion/common/log.h"
#include "proxfusion/msgs/validate.h"
#include "proxfusion/transport/qos.h"
#include "proxfusion/transport/service_main.h"

namespace {

std::string topic_suffix(const std::string& cpp_name) {
  std::string out;
  for (char c : cpp_name) out.push_back(c == ':' ? '_' : c);
  // "a__msg__B" -> "a_msg_B"
  std::string collapsed;
  for (char c : out) {
    if (c == '_' && !collapsed.empty() && collapsed.back() == '_') continue;
    collapsed.push_back(c);
  }
  return collapsed;
}

class ContractPeer {
 public:
  ContractPeer(proxfusion::ServiceContext& context, const proxfusion::pb::ContractPeerConfig& config)
      : context_(context) {
    for (const proxfusion::idl::TypeInfo* type : proxfusion::idl::all_types()) {
      const std::string topic = config.topic_prefix() + "/" + topic_suffix(type->cpp_name);
      auto writer = context.node.advertise_erased(topic + "/echo", *type, proxfusion::qos::kCommand);
      writers_.push_back(writer);
      readers_.push_back(context.node.subscribe_erased(
          topic, *type, proxfusion::qos::kCommand,
          [this, topic, type, writer](const void* sample) { on_sample(topic, *type, *writer, sample); },
          proxfusion::SubscribeOptions{256}));
    }
    PF_LOG(Info) << "echoing " << readers_.size() << " types under " << config.topic_prefix();
  }

 private:
  void on_sample(const std::string& topic, const proxfusion::idl::TypeInfo& type,
                 proxfusion::detail::WriterImpl& writer, const void* sample) {
    std::string problem;
    if (&type == &proxfusion::idl::type_info<sensor_msgs::msg::Image>()) {
      problem = proxfusion::msgs::validate_image(*static_cast<const sensor_msgs::msg::Image*>(sample));
    } else if (&type == &proxfusion::idl::type_info<sensor_msgs::msg::PointCloud2>()) {
      problem = proxfusion::msgs::validate_point_cloud(*static_cast<const sensor_msgs::msg::PointCloud2*>(sample));
    }
    if (!problem.empty()) {
      context_.diagnostics.count("malformed/" + topic);
      PF_LOG_THROTTLED(Warn, 5.0) << "dropped a malformed sample on " << topic << ": " << problem;
      return;
    }
    writer.write(sample);
  }

  proxfusion::ServiceContext& context_;
  std::vector<std::shared_ptr<proxfusion::detail::WriterImpl>> writers_;
  std::vector<std::shared_ptr<proxfusion::detail::ReaderImpl>> readers_;
};

}  // namespace

int main(int argc, char** argv) {
  proxfusion::pb::ContractPeerConfig config;
  return proxfusion::run_service(argc, argv, "contract_peer", &config, [&](proxfusion::ServiceContext& context) {
    return std::make_shared<ContractPeer>(context, config);
  });
}
