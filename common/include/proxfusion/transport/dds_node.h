#pragma once
// Node over Fast DDS. The participant and every writer/reader QoS come from the XML profiles
// file (deploy/dds/profiles.xml): the participant profile by name, the endpoint profiles by the
// names in qos.h. Only dds_node.cpp includes Fast DDS headers.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "proxfusion/transport/node.h"

namespace proxfusion {

struct DdsOptions {
  uint32_t domain_id = 0;
  std::string profiles_file;        ///< Fast DDS XML; empty: Fast DDS defaults only
  std::string participant_profile;  ///< e.g. "lan", "loopback"
  std::string participant_name;     ///< shown to other participants, e.g. "perception/cam0"
  bool log_peers = true;            ///< log peers discovered and dropped (services); off for tools
  /// When not 0, the shared-memory segment of this participant (which holds what it writes) is
  /// this size instead of the profile's (64 MiB, allocated in /dev/shm at creation): for tools
  /// that write next to nothing, such as the health checks that containers run every few seconds.
  uint32_t shm_segment_size = 0;
};

/// Applies the environment overrides PROXFUSION_DOMAIN_ID, PROXFUSION_DDS_PROFILES and
/// PROXFUSION_DDS_PARTICIPANT_PROFILE to `options`. Throws std::invalid_argument on a bad value.
DdsOptions apply_dds_environment(DdsOptions options);

class DdsNode : public Node {
 public:
  /// Throws std::runtime_error when the profiles file does not load, the participant profile
  /// does not exist or the participant cannot be created.
  DdsNode(const DdsOptions& options, Executor& executor, Diagnostics& diagnostics);
  ~DdsNode() override;

  struct DiscoveredTopic {
    std::string name;
    std::string type;
    int writers = 0;
    int readers = 0;
    bool transient_local = false;  ///< some writer keeps its last samples for late joiners
  };
  /// Topics seen on the domain (from other participants' endpoints), sorted by name.
  std::vector<DiscoveredTopic> discovered_topics() const;
  const DdsOptions& options() const;

  struct Impl;

 protected:
  std::shared_ptr<detail::WriterImpl> create_writer(const std::string& topic, const idl::TypeInfo& type,
                                                    const std::string& qos_profile, detail::ErasedCopy copy) override;
  std::shared_ptr<detail::ReaderImpl> create_reader(const std::string& topic, const idl::TypeInfo& type,
                                                    const std::string& qos_profile, detail::ReaderOptions options,
                                                    detail::ErasedHandler on_sample) override;

 private:
  std::shared_ptr<Impl> impl_;
};

/// CDR encoding of a sample of any registered type, with the 4-byte encapsulation header, as it
/// travels on the wire; and back. For tools and contract tests.
std::vector<uint8_t> serialize_sample(const idl::TypeInfo& type, const void* sample);
/// Null when the bytes do not decode as that type (they end early, a boolean is neither 0 nor 1,
/// the encapsulation is not plain CDR, ...): the samples a DdsNode reader drops and counts as
/// "malformed/<topic>" (decoded the same way; see GuardedType in dds_node.cpp).
std::shared_ptr<void> deserialize_sample(const idl::TypeInfo& type, const std::vector<uint8_t>& bytes);

}  // namespace proxfusion
