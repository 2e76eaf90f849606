// Two real processes exchange a sample of every IDL type over loopback DDS and compare it field
// by field; a participant configured without any proxfusion code discovers the topics under
// their ROS 2 type names; bad config and malformed samples are handled as promised.
#include <gtest/gtest.h>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fstream>
#include <map>
#include <mutex>
#include <set>

#include "proxfusion/idlcodec/cdr_codec.h"
#include "proxfusion/testing/test_system.h"
#include "proxfusion/transport/qos.h"
#include "proxfusion/transport/service_main.h"

namespace proxfusion {
namespace {

using namespace std::chrono_literals;
using testing::TestSystem;

std::string topic_suffix(const std::string& cpp_name) {
  std::string out;
  for (char c : cpp_name) {
    if (c == ':') {
      if (out.empty() || out.back() != '_') out.push_back('_');
    } else {
      out.push_back(c);
    }
  }
  return out;
}

idlcodec::Value* field(idlcodec::Value& value, const std::string& name) {
  for (auto& [n, v] : value.fields) {
    if (n == name) return &v;
  }
  return nullptr;
}

// The peer checks images and clouds like every service does; make their test values consistent
// (sizes that match the data) so they are echoed rather than dropped.
void make_consistent(const std::string& cpp_name, idlcodec::Value& value) {
  if (cpp_name == "sensor_msgs::msg::Image") {
    const auto bytes = static_cast<uint32_t>(field(value, "data")->bytes.size());
    field(value, "encoding")->s = "mono8";
    field(value, "width")->u = bytes;
    field(value, "height")->u = 1;
    field(value, "step")->u = bytes;
    field(value, "is_bigendian")->u = 0;
  } else if (cpp_name == "sensor_msgs::msg::PointCloud2") {
    const auto bytes = static_cast<uint32_t>(field(value, "data")->bytes.size());
    field(value, "fields")->items.clear();
    field(value, "point_step")->u = 1;
    field(value, "width")->u = bytes;
    field(value, "height")->u = 1;
    field(value, "row_step")->u = bytes;
    field(value, "is_bigendian")->b = false;
  }
}

std::string peer_config(TestSystem& system) {
  return system.write_file("contract_peer.textproto",
                           "service { instance: \"test\" heartbeat_period_s: 0.2 }\n"
                           "topic_prefix: \"rt/contract\"\n");
}

TEST(ContractRoundTrip, EveryTypeCrossesTwoProcessesFieldForField) {
  TestSystem system("contract_roundtrip");
  system.start("contract_peer", "contract_peer", {"--config", peer_config(system)});
  const idlcodec::Schema schema = idlcodec::load_project_schema();

  struct Channel {
    const idl::TypeInfo* type;
    const idlcodec::StructDef* def;
    idlcodec::Value sent;
    std::shared_ptr<detail::WriterImpl> writer;
    std::shared_ptr<detail::ReaderImpl> reader;
    std::vector<uint8_t> echoed;
  };
  std::vector<Channel> channels;
  uint64_t seed = 1;
  for (const idl::TypeInfo* type : idl::all_types()) {
    Channel channel;
    channel.type = type;
    channel.def = schema.find(type->cpp_name);
    ASSERT_NE(channel.def, nullptr) << type->cpp_name;
    channel.sent = idlcodec::make_test_value(schema, *channel.def, seed++);
    make_consistent(type->cpp_name, channel.sent);
    channels.push_back(std::move(channel));
  }
  for (Channel& channel : channels) {
    const std::string topic = "rt/contract/" + topic_suffix(channel.type->cpp_name);
    channel.writer = system.node().advertise_erased(topic, *channel.type, qos::kCommand);
    Channel* c = &channel;
    channel.reader =
        system.node().subscribe_erased(topic + "/echo", *channel.type, qos::kCommand,
                                       [c](const void* sample) { c->echoed = serialize_sample(*c->type, sample); });
  }
  ASSERT_TRUE(system.wait_for(
      [&] {
        for (const Channel& c : channels) {
          if (c.writer->matched() == 0 || c.reader->matched() == 0) return false;
        }
        return true;
      },
      30s))
      << system.logs();
  for (Channel& channel : channels) {
    auto typed = deserialize_sample(*channel.type, idlcodec::encode(schema, *channel.def, channel.sent));
    ASSERT_NE(typed, nullptr) << channel.type->cpp_name;
    ASSERT_TRUE(channel.writer->write(typed.get())) << channel.type->cpp_name;
  }
  ASSERT_TRUE(system.wait_for(
      [&] {
        for (const Channel& c : channels) {
          if (c.echoed.empty()) return false;
        }
        return true;
      },
      20s))
      << system.logs();
  for (const Channel& channel : channels) {
    const idlcodec::Value received = idlcodec::decode(schema, *channel.def, channel.echoed);
    EXPECT_EQ(idlcodec::first_difference(channel.sent, received), "") << channel.type->cpp_name;
  }
  EXPECT_GE(channels.size(), 40u);
}

// A participant built with the plain Fast DDS API, as a ROS 2 node with ROS_LOCALHOST_ONLY=1 is:
// default QoS, UDP on 127.0.0.1, no proxfusion profile, no proxfusion type.
class DiscoveryRecorder : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lock(mutex);
    types[info.info.topicName().to_string()] = info.info.typeName().to_string();
  }
  std::mutex mutex;
  std::map<std::string, std::string> types;
};

TEST(ContractRoundTrip, AForeignParticipantSeesRos2TypeNames) {
  TestSystem system("contract_foreign");
  system.start("contract_peer", "contract_peer", {"--config", peer_config(system)});

  namespace dds = eprosima::fastdds::dds;
  DiscoveryRecorder recorder;
  dds::DomainParticipantQos qos = dds::PARTICIPANT_QOS_DEFAULT;
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.push_back("127.0.0.1");
  qos.transport().user_transports.push_back(udp);
  qos.transport().use_builtin_transports = false;
  eprosima::fastrtps::rtps::Locator_t localhost;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(localhost, 127, 0, 0, 1);
  qos.wire_protocol().builtin.initialPeersList.push_back(localhost);
  dds::DomainParticipant* participant = dds::DomainParticipantFactory::get_instance()->create_participant(
      system.domain_id(), qos, &recorder, dds::StatusMask::none());
  ASSERT_NE(participant, nullptr);

  const auto seen = [&](const std::string& topic, const std::string& type) {
    std::lock_guard<std::mutex> lock(recorder.mutex);
    auto it = recorder.types.find(topic);
    return it != recorder.types.end() && it->second == type;
  };
  const bool ok = system.wait_for(
      [&] {
        return seen("rt/contract/sensor_msgs_msg_Image/echo", "sensor_msgs::msg::dds_::Image_") &&
               seen("rt/contract/sensor_msgs_msg_PointCloud2/echo", "sensor_msgs::msg::dds_::PointCloud2_") &&
               seen("rt/contract/geometry_msgs_msg_TransformStamped/echo",
                    "geometry_msgs::msg::dds_::TransformStamped_") &&
               seen(kDiagnosticsTopic, "proxfusion_msgs::msg::dds_::ServiceDiagnostics_");
      },
      30s);
  participant->set_listener(nullptr);
  dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  EXPECT_TRUE(ok) << system.logs();
}

TEST(ContractRoundTrip, ConfigWithAWrongFieldExitsNonZeroNamingFileLineAndField) {
  TestSystem system("contract_bad_config");
  const std::string config = system.write_file("bad.textproto",
                                               "service { instance: \"test\" }\n"
                                               "topic_prefx: \"rt/contract\"\n");
  auto& peer = system.start("contract_peer", "contract_peer", {"--config", config});
  ASSERT_TRUE(peer.wait_for_exit(10s));
  EXPECT_EQ(peer.exit_code(), 2);
  std::ifstream log(system.log_dir() + "/contract_peer.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find(config + ":2:"), std::string::npos) << text;
  EXPECT_NE(text.find("topic_prefx"), std::string::npos) << text;
}

TEST(ContractRoundTrip, MalformedSamplesAreDroppedAndCountedAndTheServiceKeepsRunning) {
  TestSystem system("contract_malformed");
  system.start("contract_peer", "contract_peer", {"--config", peer_config(system)});
  auto image_pub = system.node().advertise<sensor_msgs::msg::Image>("rt/contract/sensor_msgs_msg_Image", qos::kCommand);
  auto cloud_pub =
      system.node().advertise<sensor_msgs::msg::PointCloud2>("rt/contract/sensor_msgs_msg_PointCloud2", qos::kCommand);
  int good_echoes = 0;
  auto echo_sub = system.node().subscribe<sensor_msgs::msg::Image>(
      "rt/contract/sensor_msgs_msg_Image/echo", qos::kCommand, [&](const sensor_msgs::msg::Image&) { ++good_echoes; });
  std::map<std::string, uint64_t> counters;
  auto diag_sub = system.node().subscribe<proxfusion_msgs::msg::ServiceDiagnostics>(
      kDiagnosticsTopic, qos::kLatched, [&](const proxfusion_msgs::msg::ServiceDiagnostics& d) {
        if (d.service() != "contract_peer") return;
        for (const auto& c : d.counters()) counters[c.name()] = c.value();
      });
  ASSERT_TRUE(system.wait_for(
      [&] {
        return image_pub.matched_subscribers() > 0 && cloud_pub.matched_subscribers() > 0 &&
               echo_sub.matched_publishers() > 0;
      },
      30s))
      << system.logs();

  sensor_msgs::msg::Image bad_image;
  bad_image.width(4);
  bad_image.height(2);
  bad_image.encoding("rgb8");
  bad_image.step(12);
  bad_image.data().resize(23);  // step * height is 24
  image_pub.publish(bad_image);
  sensor_msgs::msg::PointCloud2 bad_cloud;
  bad_cloud.width(10);
  bad_cloud.height(1);
  bad_cloud.point_step(16);
  bad_cloud.row_step(160);
  bad_cloud.data().resize(16);  // row_step * height is 160
  cloud_pub.publish(bad_cloud);
  sensor_msgs::msg::Image good_image = bad_image;
  good_image.data().resize(24);
  image_pub.publish(good_image);

  EXPECT_TRUE(system.wait_for(
      [&] {
        return good_echoes == 1 && counters["malformed/rt/contract/sensor_msgs_msg_Image"] == 1 &&
               counters["malformed/rt/contract/sensor_msgs_msg_PointCloud2"] == 1;
      },
      20s))
      << "echoes " << good_echoes << "\n"
      << system.logs();
  EXPECT_TRUE(system.process("contract_peer").running());
}

}  // namespace
}  // namespace proxfusion
