// Two real processes exchange a sample of every IDL type over loopback DDS and compare it field
// by field; a participant configured without any proxfusion code discovers the topics under
// their ROS 2 type names; bad config and malformed samples are handled as promised.
#include <gtest/gtest.h>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <atomic>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <vector>

#include "proxfusion/idlcodec/cdr_codec.h"
#include "proxfusion/testing/test_system.h"
#include "proxfusion/transport/qos.h"
#include "proxfusion/transport/service_main.h"

namespace proxfusion {
namespace {

using namespace std::chrono_literals;
using eprosima::fastrtps::types::ReturnCode_t;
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

// Puts bytes on the wire as they are, under a project type's DDS name: what a peer with a bug,
// another implementation or a corrupted shared-memory segment may deliver.
class RawBytesType : public eprosima::fastdds::dds::TopicDataType {
 public:
  explicit RawBytesType(const std::string& dds_name) {
    setName(dds_name.c_str());
    m_typeSize = 64 * 1024;
    m_isGetKeyDefined = false;
    auto_fill_type_object(false);
    auto_fill_type_information(false);
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    const auto& bytes = *static_cast<std::vector<uint8_t>*>(data);
    if (bytes.size() > payload->max_size) return false;
    std::copy(bytes.begin(), bytes.end(), payload->data);
    payload->length = static_cast<uint32_t>(bytes.size());
    payload->encapsulation = bytes.size() > 1 && bytes[1] == 0 ? CDR_BE : CDR_LE;
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t*, void*) override { return false; }
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<uint32_t>(static_cast<std::vector<uint8_t>*>(data)->size()); };
  }
  void* createData() override { return new std::vector<uint8_t>(); }
  void deleteData(void* data) override { delete static_cast<std::vector<uint8_t>*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

// Regression (fuzz target cdr): Fast DDS 2.9 passes on what the type support throws while a
// reader takes a sample, and ignores a sample that ends early. A boolean byte of 2 or an unknown
// encapsulation ended the receiving process (an uncaught BadParamException); a truncated sample
// reached the service half-decoded, as valid data.
TEST(ContractRoundTrip, SamplesThatDoNotDecodeAreDroppedAndCountedAndTheServiceKeepsRunning) {
  TestSystem system("contract_undecodable");
  system.start("contract_peer", "contract_peer", {"--config", peer_config(system)});
  const std::string image_topic = "rt/contract/sensor_msgs_msg_Image";
  const std::string cloud_topic = "rt/contract/sensor_msgs_msg_PointCloud2";
  // Echoes of the probes (width 2) and of the last good samples (width 3).
  std::atomic<int> image_echoes{0};
  std::atomic<int> cloud_echoes{0};
  std::atomic<int> last_image_echoes{0};
  std::atomic<int> last_cloud_echoes{0};
  auto image_echo = system.node().subscribe<sensor_msgs::msg::Image>(
      image_topic + "/echo", qos::kCommand,
      [&](const sensor_msgs::msg::Image& m) { ++(m.width() == 3 ? last_image_echoes : image_echoes); });
  auto cloud_echo = system.node().subscribe<sensor_msgs::msg::PointCloud2>(
      cloud_topic + "/echo", qos::kCommand,
      [&](const sensor_msgs::msg::PointCloud2& m) { ++(m.width() == 3 ? last_cloud_echoes : cloud_echoes); });
  std::mutex counters_mutex;
  std::map<std::string, uint64_t> counters;
  auto diag_sub = system.node().subscribe<proxfusion_msgs::msg::ServiceDiagnostics>(
      kDiagnosticsTopic, qos::kLatched, [&](const proxfusion_msgs::msg::ServiceDiagnostics& d) {
        if (d.service() != "contract_peer") return;
        std::lock_guard<std::mutex> lock(counters_mutex);
        for (const auto& c : d.counters()) counters[c.name()] = c.value();
      });
  const auto counter = [&](const std::string& name) {
    std::lock_guard<std::mutex> lock(counters_mutex);
    return counters[name];
  };

  // Writers of raw bytes in a participant of their own (the node's has the real types registered).
  namespace dds = eprosima::fastdds::dds;
  dds::DomainParticipantQos pqos = dds::PARTICIPANT_QOS_DEFAULT;
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.push_back("127.0.0.1");
  pqos.transport().user_transports.push_back(udp);
  pqos.transport().use_builtin_transports = false;
  eprosima::fastrtps::rtps::Locator_t localhost;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(localhost, 127, 0, 0, 1);
  pqos.wire_protocol().builtin.initialPeersList.push_back(localhost);
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipant* participant = factory->create_participant(system.domain_id(), pqos);
  ASSERT_NE(participant, nullptr);
  dds::Publisher* publisher = participant->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  const auto raw_writer = [&](const std::string& topic, const idl::TypeInfo& type) -> dds::DataWriter* {
    dds::TypeSupport raw(new RawBytesType(type.dds_name));
    if (raw.register_type(participant) != ReturnCode_t::RETCODE_OK) return nullptr;
    dds::Topic* dds_topic = participant->create_topic(topic, type.dds_name, dds::TOPIC_QOS_DEFAULT);
    dds::DataWriterQos wqos = dds::DATAWRITER_QOS_DEFAULT;
    wqos.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
    wqos.history().kind = dds::KEEP_ALL_HISTORY_QOS;
    return dds_topic ? publisher->create_datawriter(dds_topic, wqos) : nullptr;
  };
  dds::DataWriter* image_writer = raw_writer(image_topic, idl::type_info<sensor_msgs::msg::Image>());
  dds::DataWriter* cloud_writer = raw_writer(cloud_topic, idl::type_info<sensor_msgs::msg::PointCloud2>());
  const auto cleanup = [&] {
    participant->delete_contained_entities();
    factory->delete_participant(participant);
  };
  if (!image_writer || !cloud_writer) cleanup();
  ASSERT_NE(image_writer, nullptr);
  ASSERT_NE(cloud_writer, nullptr);

  const auto image = [](uint32_t width) {
    sensor_msgs::msg::Image m;
    m.width(width);
    m.height(2);
    m.encoding("mono8");
    m.step(width);
    m.data().assign(2 * width, 9);
    return serialize_sample(idl::type_info<sensor_msgs::msg::Image>(), &m);
  };
  const auto cloud = [](uint32_t width) {
    sensor_msgs::msg::PointCloud2 m;
    m.width(width);
    m.height(1);
    m.point_step(1);
    m.row_step(width);
    m.data().assign(width, 0);
    return serialize_sample(idl::type_info<sensor_msgs::msg::PointCloud2>(), &m);
  };
  std::vector<uint8_t> probe_image = image(2), probe_cloud = cloud(2);
  // A volatile reader only gets what is written after it has matched the writer: write probes
  // until both come back.
  const bool matched = system.wait_for(
      [&] {
        image_writer->write(&probe_image);
        cloud_writer->write(&probe_cloud);
        return image_echoes > 0 && cloud_echoes > 0;
      },
      30s);
  if (!matched) cleanup();
  ASSERT_TRUE(matched) << system.logs();

  std::vector<uint8_t> last_image = image(3), last_cloud = cloud(3);
  std::vector<uint8_t> bad_encapsulation = last_image;
  bad_encapsulation[0] = 0x01;                                               // not CDR_LE / CDR_BE
  std::vector<uint8_t> truncated(last_image.begin(), last_image.end() - 5);  // ends in `data`
  std::vector<uint8_t> bad_boolean = last_cloud;
  ASSERT_EQ(bad_boolean.back(), 0u);  // is_dense, the last member
  bad_boolean.back() = 2;
  for (std::vector<uint8_t>* sample : {&bad_encapsulation, &truncated, &last_image}) {
    ASSERT_TRUE(image_writer->write(sample));
  }
  ASSERT_TRUE(cloud_writer->write(&bad_boolean));
  ASSERT_TRUE(cloud_writer->write(&last_cloud));
  const bool dropped = system.wait_for(
      [&] {
        return last_image_echoes > 0 && last_cloud_echoes > 0 && counter("malformed/" + image_topic) == 2 &&
               counter("malformed/" + cloud_topic) == 1;
      },
      20s);
  cleanup();
  EXPECT_TRUE(dropped) << "malformed images " << counter("malformed/" + image_topic) << ", clouds "
                       << counter("malformed/" + cloud_topic) << "\n"
                       << system.logs();
  EXPECT_TRUE(system.process("contract_peer").running()) << system.logs();
  // Only the good ones came back (a half-decoded truncated image would have width 3 too).
  EXPECT_EQ(last_image_echoes.load(), 1);
  EXPECT_EQ(last_cloud_echoes.load(), 1);
}

}  // namespace
}  // namespace proxfusion
