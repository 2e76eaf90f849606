#include "proxfusion/transport/dds_node.h"

#include <fastdds/rtps/common/SerializedPayload.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "proxfusion/common/log.h"

namespace proxfusion {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

std::mutex g_profiles_mutex;
std::set<std::string> g_loaded_profiles;

void load_profiles_once(const std::string& path) {
  if (path.empty()) return;
  std::lock_guard<std::mutex> lock(g_profiles_mutex);
  if (g_loaded_profiles.count(path)) return;
  if (dds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("cannot load Fast DDS profiles from " + path);
  }
  g_loaded_profiles.insert(path);
}

// What a type support's deserialize() throws, Fast DDS 2.9 passes on through take_next_sample()
// and out of the reader's listener: one sample with a boolean other than 0 or 1 or an unknown
// encapsulation (Fast CDR's BadParamException) ended the process. A sample that does not decode
// (deserialize() false) it skips but keeps in the reader's history, where it takes a slot (all
// of a KEEP_ALL history, in the end) and is decoded again at every take. So every type this node
// registers is wrapped in a GuardedType: a sample that does not decode counts as decoded, to be
// taken out of the history, and the reader, told on the same thread (take_next_sample()
// deserializes synchronously), drops and counts it.
thread_local bool t_sample_did_not_decode = false;

bool guarded_deserialize(dds::TopicDataType& type, eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) {
  bool ok = false;
  try {
    ok = type.deserialize(payload, data);
  } catch (...) {
    ok = false;  // Fast CDR's NotEnoughMemoryException and BadParamException, std::bad_alloc
  }
  return ok;
}

class GuardedType : public dds::TopicDataType {
 public:
  explicit GuardedType(dds::TopicDataType* inner) : inner_(inner) {
    setName(inner_->getName());
    m_typeSize = inner_->m_typeSize;
    m_isGetKeyDefined = inner_->m_isGetKeyDefined;
    auto_fill_type_object(inner_->auto_fill_type_object());
    auto_fill_type_information(inner_->auto_fill_type_information());
    if (inner_->type_identifier()) type_identifier(*inner_->type_identifier());
    if (inner_->type_object()) type_object(*inner_->type_object());
    if (inner_->type_information()) type_information(*inner_->type_information());
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    return inner_->serialize(data, payload);
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    if (!guarded_deserialize(*inner_, payload, data)) t_sample_did_not_decode = true;
    return true;  // taken all the same (see above)
  }
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    return inner_->getSerializedSizeProvider(data);
  }
  void* createData() override { return inner_->createData(); }
  void deleteData(void* data) override { inner_->deleteData(data); }
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool force_md5) override {
    return inner_->getKey(data, handle, force_md5);
  }
  bool is_bounded() const override { return inner_->is_bounded(); }
  bool is_plain() const override { return inner_->is_plain(); }
  bool construct_sample(void* memory) const override { return inner_->construct_sample(memory); }

 private:
  std::unique_ptr<dds::TopicDataType> inner_;
};

std::string guid_key(const eprosima::fastrtps::rtps::GUID_t& guid) {
  std::ostringstream out;
  out << guid;
  return out.str();
}

// Fast DDS 2.9 (Debian 12) shared-memory restart hazard: a participant killed hard leaves its
// shared-memory port ("/dev/shm/fastrtps_port<N>") behind; a successor that gets the same port
// number finds it dead and recreates it, while peers that had the old one open keep writing into
// the unlinked segment, and the successor hears nothing from them. The port number follows from
// the participant id, which Fast DDS picks per process (so a restarted service, and every
// container, starts from 0). Here a participant whose transports include shared memory gets an
// explicit id whose ports no participant of this IPC namespace had before, so a restarted one
// never reuses a port its peers may still have open. The choice is serialized across processes (and
// containers sharing /dev/shm) by a lock file held until the participant exists.
bool uses_shared_memory(const dds::DomainParticipantQos& qos) {
  if (qos.transport().use_builtin_transports) return true;  // builtin: UDPv4 + SHM
  for (const auto& transport : qos.transport().user_transports) {
    if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(transport)) return true;
  }
  return false;
}

// A port some participant of this IPC namespace had: its file stays after a crash (with the
// lock file "_el"/"_sl") and after a clean close too (without). Neither may be taken again:
// peers that had the old port open keep writing into it once it is recreated. Measured in
// compose: a coordinator that exited and came back on its own cleanly closed port did not hear
// calibration; per-check health participants reusing each other's ports stopped hearing services.
// `proxfusion shm-clean --ports` (system down) or a new IPC namespace (every compose `up`)
// gives the ids back.
bool shm_port_taken_before(const std::string& dir, uint32_t port) {
  const std::string base = dir + "/fastrtps_port" + std::to_string(port);
  struct stat st {};
  return ::stat(base.c_str(), &st) == 0 || ::stat((base + "_el").c_str(), &st) == 0 ||
         ::stat((base + "_sl").c_str(), &st) == 0;
}

bool udp_port_free(uint32_t port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return true;  // cannot tell: let Fast DDS find out
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_ANY);
  address.sin_port = htons(static_cast<uint16_t>(port));
  const bool free = ::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0;
  ::close(fd);
  return free;
}

class ParticipantIdLock {
 public:
  explicit ParticipantIdLock(const std::string& dir) {
    fd_ = ::open((dir + "/proxfusion_participant_ids.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd_ >= 0 && ::flock(fd_, LOCK_EX) != 0) {
      ::close(fd_);
      fd_ = -1;
    }
  }
  ~ParticipantIdLock() {
    if (fd_ >= 0) ::close(fd_);  // releases the lock
  }
  ParticipantIdLock(const ParticipantIdLock&) = delete;
  ParticipantIdLock& operator=(const ParticipantIdLock&) = delete;

 private:
  int fd_ = -1;
};

// The lowest participant id whose unicast ports (metatraffic and user) are free, or -1
// (Fast DDS's automatic choice) when every id of the domain's range was.
int32_t fresh_participant_id(uint32_t domain, const dds::DomainParticipantQos& qos, const std::string& dir) {
  const auto& port = qos.wire_protocol().port;
  const uint32_t first = port.portBase + port.domainIDGain * domain;
  const uint32_t highest_offset = std::max(port.offsetd1, port.offsetd3);
  for (int32_t id = 0;; ++id) {
    const uint32_t meta = first + port.offsetd1 + port.participantIDGain * static_cast<uint32_t>(id);
    const uint32_t user = first + port.offsetd3 + port.participantIDGain * static_cast<uint32_t>(id);
    if (highest_offset + port.participantIDGain * static_cast<uint32_t>(id) >= port.domainIDGain || user > 65535) {
      return -1;
    }
    if (shm_port_taken_before(dir, meta) || shm_port_taken_before(dir, user)) continue;
    if (!udp_port_free(meta) || !udp_port_free(user)) continue;
    return id;
  }
}

}  // namespace

DdsOptions apply_dds_environment(DdsOptions options) {
  if (const char* domain = std::getenv("PROXFUSION_DOMAIN_ID"); domain && *domain) {
    char* end = nullptr;
    const long value = std::strtol(domain, &end, 10);
    if (*end != '\0' || value < 0 || value > 232) {
      throw std::invalid_argument(std::string("PROXFUSION_DOMAIN_ID must be 0..232, is '") + domain + "'");
    }
    options.domain_id = static_cast<uint32_t>(value);
  }
  if (const char* profiles = std::getenv("PROXFUSION_DDS_PROFILES"); profiles && *profiles) {
    options.profiles_file = profiles;
  }
  if (const char* profile = std::getenv("PROXFUSION_DDS_PARTICIPANT_PROFILE"); profile && *profile) {
    options.participant_profile = profile;
  }
  return options;
}

// Participant-wide state, shared by the node and every endpoint it created, so that an endpoint
// outliving the node still tears down in the right order.
struct DdsNode::Impl : public dds::DomainParticipantListener {
  DdsOptions options;
  dds::DomainParticipant* participant = nullptr;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;
  std::mutex mutex;  // guards topics and registered types
  std::map<std::string, dds::Topic*> topics;
  std::map<std::string, dds::TypeSupport> types;

  mutable std::mutex discovery_mutex;
  // endpoint guid -> (topic, type, is_writer)
  struct Endpoint {
    std::string topic;
    std::string type;
    bool writer;
    bool transient_local;
  };
  std::map<std::string, Endpoint> endpoints;

  ~Impl() override {
    if (participant) {
      participant->set_listener(nullptr);
      participant->delete_contained_entities();
      dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
    }
  }

  // Peers coming and going, in the service's log: the first place to look when a restarted
  // service is not heard from (a peer that crashed is only dropped when its lease expires).
  void on_participant_discovery(dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
    if (!options.log_peers) return;
    const char* what = nullptr;
    switch (info.status) {
      case Status::DISCOVERED_PARTICIPANT:
        what = "discovered";
        break;
      case Status::REMOVED_PARTICIPANT:
        what = "left";
        break;
      case Status::DROPPED_PARTICIPANT:
        what = "dropped (its lease expired: crashed or unreachable)";
        break;
      default:
        return;
    }
    std::ostringstream guid;
    guid << info.info.m_guid.guidPrefix;
    PF_LOG(Info) << "DDS peer '" << info.info.m_participantName.to_string() << "' (" << guid.str() << ") " << what;
  }

  void on_publisher_discovery(dds::DomainParticipant*, eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERY_STATUS;
    std::lock_guard<std::mutex> lock(discovery_mutex);
    const std::string key = guid_key(info.info.guid());
    if (info.status == Status::DISCOVERED_WRITER) {
      endpoints[key] = {info.info.topicName().to_string(), info.info.typeName().to_string(), true,
                        info.info.m_qos.m_durability.kind != dds::VOLATILE_DURABILITY_QOS};
    } else if (info.status == Status::REMOVED_WRITER) {
      endpoints.erase(key);
    }
  }

  void on_subscriber_discovery(dds::DomainParticipant*, eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ReaderDiscoveryInfo::DISCOVERY_STATUS;
    std::lock_guard<std::mutex> lock(discovery_mutex);
    const std::string key = guid_key(info.info.guid());
    if (info.status == Status::DISCOVERED_READER) {
      endpoints[key] = {info.info.topicName().to_string(), info.info.typeName().to_string(), false, false};
    } else if (info.status == Status::REMOVED_READER) {
      endpoints.erase(key);
    }
  }

  dds::TypeSupport& register_type(const idl::TypeInfo& type) {
    auto it = types.find(type.dds_name);
    if (it != types.end()) return it->second;
    dds::TypeSupport support(new GuardedType(static_cast<dds::TopicDataType*>(type.new_topic_data_type())));
    if (support.register_type(participant) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("cannot register DDS type " + type.dds_name);
    }
    return types.emplace(type.dds_name, support).first->second;
  }

  dds::Topic* topic_for(const std::string& name, const idl::TypeInfo& type) {
    auto it = topics.find(name);
    if (it != topics.end()) {
      if (it->second->get_type_name() != type.dds_name) {
        throw std::logic_error("topic " + name + " is used with type " + it->second->get_type_name() + " and " +
                               type.dds_name + " in one process");
      }
      return it->second;
    }
    register_type(type);
    dds::Topic* topic = participant->create_topic(name, type.dds_name, dds::TOPIC_QOS_DEFAULT);
    if (!topic) throw std::runtime_error("cannot create DDS topic " + name);
    topics[name] = topic;
    return topic;
  }
};

namespace {

class DdsWriter : public detail::WriterImpl {
 public:
  DdsWriter(std::shared_ptr<DdsNode::Impl> node, dds::DataWriter* writer, std::string topic, Diagnostics& diagnostics)
      : node_(std::move(node)), writer_(writer), topic_(std::move(topic)), diagnostics_(diagnostics) {}
  ~DdsWriter() override {
    std::lock_guard<std::mutex> lock(node_->mutex);
    node_->publisher->delete_datawriter(writer_);
  }
  bool write(const void* sample) override { return writer_->write(const_cast<void*>(sample)); }
  size_t matched() const override {
    dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return static_cast<size_t>(std::max(0, status.current_count));
  }

  // Loans exist for plain types only (Fast DDS answers ILLEGAL_OPERATION for the others, which
  // is remembered: the caller then fills a heap sample, as it would without loans). A plain
  // type's loan can fail when every sample of the writer's pool is still held (OUT_OF_RESOURCES:
  // readers on this host have not taken them yet); that is counted as "loans/refused/<topic>"
  // and the caller falls back to a heap sample for that one publish.
  void* loan() override {
    if (!loans_supported_) return nullptr;
    void* sample = nullptr;
    const ReturnCode_t code = writer_->loan_sample(sample);
    if (code == ReturnCode_t::RETCODE_OK) return sample;
    if (code == ReturnCode_t::RETCODE_ILLEGAL_OPERATION) {
      loans_supported_ = false;
    } else {
      diagnostics_.count("loans/refused/" + topic_);
    }
    return nullptr;
  }
  bool write_loan(void* sample) override {
    if (writer_->write(sample)) return true;
    // Not published: the loan is still ours to give back.
    writer_->discard_loan(sample);
    return false;
  }
  void discard_loan(void* sample) override { writer_->discard_loan(sample); }

 private:
  std::shared_ptr<DdsNode::Impl> node_;
  dds::DataWriter* writer_;
  std::string topic_;
  Diagnostics& diagnostics_;
  std::atomic<bool> loans_supported_{true};  // a publisher may be used from more than one thread
};

// Samples a reader decodes into, kept for reuse once the service is done with them: a sample of
// a large type (the 1.5 MB plain frame) then costs no allocation, no zero-fill by its
// constructor and no fresh pages. (In tools/bench the frame's latency did not change beyond the
// bench's run-to-run spread; what it saves is CPU, not hand-over time.) Decoding overwrites
// every member, so a reused sample carries nothing of the last one. Shared with the deleters of
// samples still out, which may outlive the reader.
class SamplePool {
 public:
  explicit SamplePool(dds::TypeSupport type) : type_(std::move(type)) {}
  ~SamplePool() {
    for (void* sample : free_) type_->deleteData(sample);
  }
  void* acquire() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!free_.empty()) {
        void* sample = free_.back();
        free_.pop_back();
        return sample;
      }
    }
    return type_->createData();
  }
  void release(void* sample) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (free_.size() < kKeep) {
        free_.push_back(sample);
        return;
      }
    }
    type_->deleteData(sample);
  }

 private:
  static constexpr size_t kKeep = 4;  // a mailbox's worth in flight, plus the one being decoded
  dds::TypeSupport type_;
  std::mutex mutex_;
  std::vector<void*> free_;
};

// A collection Fast DDS fills with loans only (take() with an empty one lends its own samples):
// it holds pointers to samples of any type, so it cannot own (allocate) any. Fast DDS's own
// collections derive the same way; LoanableCollection's destructor is public and not virtual, so
// never delete one through a base pointer (nothing here does).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
class LentSamples final : public dds::LoanableCollection {
 protected:
  // Only called for a collection that owns its buffer and must grow; a LentSamples is always empty
  // when taken into, so take() lends and never calls this.
  void resize(size_type) override {}
};
#pragma GCC diagnostic pop

// A reader's lent samples and the reader itself. Fast DDS will not delete a reader while loans are
// out, and a lent sample may still wait in a mailbox, or in a service's hands, after the
// subscription is gone; so the reader is deleted by whichever comes last, its owner's close() or
// the last loan given back. Shared by the reader's owner and every lent sample.
class LoanKeeper {
 public:
  explicit LoanKeeper(std::shared_ptr<DdsNode::Impl> node) : node_(std::move(node)) {}
  void attach(dds::DataReader* reader) { reader_ = reader; }
  dds::DataReader* reader() const { return reader_; }

  struct Loan {
    LentSamples data;
    dds::SampleInfoSeq infos;
    bool given_back = false;  // under the keeper's mutex
  };
  // Fast DDS calls the listener (where samples are taken and lent()) holding the reader's own
  // lock; so no call into Fast DDS is made here while this keeper's mutex is held: the other
  // order, on another thread, would deadlock the two. reader_ itself stays while a loan is out.
  void lent() {
    std::lock_guard<std::mutex> lock(mutex_);
    ++outstanding_;
  }
  void give_back(Loan& loan) {
    reader_->return_loan(loan.data, loan.infos);
    bool last = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      loan.given_back = true;
      --outstanding_;
      last = closed_ && outstanding_ == 0;
    }
    if (last) delete_reader();
  }
  void close() {
    bool now = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
      now = outstanding_ == 0;
    }
    if (now) delete_reader();
  }
  bool intact(const Loan& loan) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      // After its loan, a sample may be anyone's: asking then is a caller's bug, answered "torn".
      if (loan.given_back) return false;
    }
    return reader_->is_sample_valid(loan.data.buffer()[0], &loan.infos[0]);
  }

 private:
  // Once: by close() with no loan out, or by the last give_back() after close().
  void delete_reader() {
    std::lock_guard<std::mutex> lock(node_->mutex);
    node_->subscriber->delete_datareader(reader_);
    reader_ = nullptr;
  }
  std::shared_ptr<DdsNode::Impl> node_;  // the participant outlives its last reader
  dds::DataReader* reader_ = nullptr;
  std::mutex mutex_;
  size_t outstanding_ = 0;
  bool closed_ = false;
};

// The check of a lent sample: Fast DDS compares the sample's sequence number in the writer's pool
// with the one it was taken with (data-sharing), so it tells whether the writer has reused it.
class LoanCheck : public SampleCheck {
 public:
  LoanCheck(std::shared_ptr<LoanKeeper> keeper, std::shared_ptr<LoanKeeper::Loan> loan)
      : keeper_(std::move(keeper)), loan_(std::move(loan)) {}
  bool intact() const override { return keeper_->intact(*loan_); }

 private:
  std::shared_ptr<LoanKeeper> keeper_;
  std::shared_ptr<LoanKeeper::Loan> loan_;
};

class DdsReader : public detail::ReaderImpl, public dds::DataReaderListener {
 public:
  DdsReader(std::shared_ptr<DdsNode::Impl> node, dds::TypeSupport type, detail::ReaderOptions options,
            detail::ErasedHandler handler, std::string topic, Diagnostics& diagnostics)
      : keeper_(std::make_shared<LoanKeeper>(node)),
        pool_(std::make_shared<SamplePool>(type)),
        type_(std::move(type)),
        // Lent samples of a type that is not plain would be decoded into the reader's own
        // samples anyway: those are copied as usual.
        in_place_(options.in_place && type_->is_plain()),
        handler_(std::move(handler)),
        topic_(std::move(topic)),
        malformed_(diagnostics.counter("malformed/" + topic_)) {}
  ~DdsReader() override {
    if (!keeper_->reader()) return;
    keeper_->reader()->set_listener(nullptr);
    keeper_->close();  // now, or when the last lent sample comes back
  }
  void attach(dds::DataReader* reader) { keeper_->attach(reader); }
  size_t matched() const override {
    dds::SubscriptionMatchedStatus status;
    keeper_->reader()->get_subscription_matched_status(status);
    return static_cast<size_t>(std::max(0, status.current_count));
  }

  void on_data_available(dds::DataReader* reader) override {
    if (in_place_) {
      take_lent(reader);
    } else {
      take_copies(reader);
    }
  }

 private:
  // Each sample copied (decoded) out of the reader's history into a pooled sample.
  void take_copies(dds::DataReader* reader) {
    dds::SampleInfo info;
    std::shared_ptr<SamplePool> pool = pool_;
    void* data = pool->acquire();
    for (;;) {
      t_sample_did_not_decode = false;
      if (reader->take_next_sample(data, &info) != ReturnCode_t::RETCODE_OK) break;
      if (!info.valid_data) continue;  // instance state changes carry no sample
      if (t_sample_did_not_decode) {
        // Out of the history now; `data` holds a part of it at most (the next decode overwrites it).
        count_malformed();
        continue;
      }
      handler_(
          {std::shared_ptr<const void>(data, [pool](const void* p) { pool->release(const_cast<void*>(p)); }), nullptr});
      data = pool->acquire();
    }
    pool->release(data);
  }

  // Each sample lent: from a writer on this host with data-sharing, the writer's own sample in
  // its pool (no copy at all); otherwise (a writer elsewhere, or one that does not share) the
  // reader's sample that Fast DDS decoded it into. The loan goes back when the handler's last
  // reference to the sample goes.
  void take_lent(dds::DataReader* reader) {
    for (;;) {
      auto loan = std::make_shared<LoanKeeper::Loan>();
      t_sample_did_not_decode = false;
      if (reader->take(loan->data, loan->infos, 1) != ReturnCode_t::RETCODE_OK) break;
      if (loan->infos.length() == 0) {
        reader->return_loan(loan->data, loan->infos);
        break;
      }
      if (!loan->infos[0].valid_data || t_sample_did_not_decode) {
        if (t_sample_did_not_decode) count_malformed();
        reader->return_loan(loan->data, loan->infos);
        continue;
      }
      keeper_->lent();
      std::shared_ptr<LoanKeeper> keeper = keeper_;
      std::shared_ptr<const void> sample(loan->data.buffer()[0],
                                         [keeper, loan](const void*) { keeper->give_back(*loan); });
      handler_({sample, std::make_shared<LoanCheck>(keeper_, loan)});
    }
  }

  void count_malformed() {
    malformed_.increment();
    PF_LOG_THROTTLED(Warn, 5.0) << "dropped a sample on " << topic_ << " that does not decode as " << type_->getName();
  }

  std::shared_ptr<LoanKeeper> keeper_;
  std::shared_ptr<SamplePool> pool_;
  dds::TypeSupport type_;
  bool in_place_;
  detail::ErasedHandler handler_;
  std::string topic_;
  Counter& malformed_;
};

}  // namespace

DdsNode::DdsNode(const DdsOptions& options, Executor& executor, Diagnostics& diagnostics)
    : Node(executor, diagnostics), impl_(std::make_shared<Impl>()) {
  impl_->options = options;
  load_profiles_once(options.profiles_file);
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipantQos qos;
  if (!options.participant_profile.empty() &&
      factory->get_participant_qos_from_profile(options.participant_profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error(
        "no participant profile '" + options.participant_profile + "' in " +
        (options.profiles_file.empty() ? std::string("(no profiles file)") : options.profiles_file));
  }
  if (!options.participant_name.empty()) qos.name(options.participant_name);
  if (options.shm_segment_size > 0) {
    for (auto& transport : qos.transport().user_transports) {
      auto shm = std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(transport);
      if (!shm) continue;
      // A copy: the profile's descriptor is shared with every participant made from it.
      auto small = std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(*shm);
      small->segment_size(std::max(options.shm_segment_size, shm->max_message_size() + (1u << 20)));
      transport = small;
    }
  }
  std::unique_ptr<ParticipantIdLock> id_lock;
  const std::string shm_dir = "/dev/shm";
  struct stat shm_stat {};
  if (qos.wire_protocol().participant_id < 0 && uses_shared_memory(qos) && ::stat(shm_dir.c_str(), &shm_stat) == 0) {
    id_lock = std::make_unique<ParticipantIdLock>(shm_dir);
    const int32_t id = fresh_participant_id(options.domain_id, qos, shm_dir);
    if (id >= 0) {
      qos.wire_protocol().participant_id = id;
      if (options.log_peers) {
        PF_LOG(Info) << "DDS participant id " << id << " (shared-memory ports never used here)";
      }
    } else {
      PF_LOG(Warn) << "every DDS participant id of domain " << options.domain_id
                   << " has had its shared-memory ports in " << shm_dir
                   << " (run `proxfusion shm-clean --ports` while the system is down); Fast DDS picks one";
    }
  }
  impl_->participant = factory->create_participant(options.domain_id, qos, impl_.get(), dds::StatusMask::none());
  id_lock.reset();
  if (!impl_->participant) {
    throw std::runtime_error("cannot create DDS participant on domain " + std::to_string(options.domain_id));
  }
  impl_->publisher = impl_->participant->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  impl_->subscriber = impl_->participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (!impl_->publisher || !impl_->subscriber) throw std::runtime_error("cannot create DDS publisher/subscriber");
}

DdsNode::~DdsNode() = default;

const DdsOptions& DdsNode::options() const { return impl_->options; }

std::shared_ptr<detail::WriterImpl> DdsNode::create_writer(const std::string& topic, const idl::TypeInfo& type,
                                                           const std::string& qos_profile, detail::ErasedCopy) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  dds::Topic* dds_topic = impl_->topic_for(topic, type);
  dds::DataWriter* writer = impl_->publisher->create_datawriter_with_profile(dds_topic, qos_profile);
  if (!writer)
    throw std::runtime_error("cannot create writer on " + topic + " (is QoS profile '" + qos_profile + "' defined?)");
  return std::make_shared<DdsWriter>(impl_, writer, topic, diagnostics());
}

std::shared_ptr<detail::ReaderImpl> DdsNode::create_reader(const std::string& topic, const idl::TypeInfo& type,
                                                           const std::string& qos_profile,
                                                           detail::ReaderOptions options,
                                                           detail::ErasedHandler on_sample) {
  std::shared_ptr<DdsReader> reader;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    dds::Topic* dds_topic = impl_->topic_for(topic, type);
    reader = std::make_shared<DdsReader>(impl_, impl_->register_type(type), options, std::move(on_sample), topic,
                                         diagnostics());
    dds::DataReader* dds_reader = impl_->subscriber->create_datareader_with_profile(
        dds_topic, qos_profile, reader.get(), dds::StatusMask::data_available());
    if (!dds_reader)
      throw std::runtime_error("cannot create reader on " + topic + " (is QoS profile '" + qos_profile + "' defined?)");
    reader->attach(dds_reader);
  }
  return reader;
}

std::vector<DdsNode::DiscoveredTopic> DdsNode::discovered_topics() const {
  std::map<std::pair<std::string, std::string>, DiscoveredTopic> by_topic;
  {
    std::lock_guard<std::mutex> lock(impl_->discovery_mutex);
    for (const auto& [guid, endpoint] : impl_->endpoints) {
      DiscoveredTopic& entry = by_topic[{endpoint.topic, endpoint.type}];
      entry.name = endpoint.topic;
      entry.type = endpoint.type;
      (endpoint.writer ? entry.writers : entry.readers) += 1;
      entry.transient_local = entry.transient_local || endpoint.transient_local;
    }
  }
  std::vector<DiscoveredTopic> out;
  for (auto& [key, entry] : by_topic) out.push_back(entry);
  return out;
}

std::vector<uint8_t> serialize_sample(const idl::TypeInfo& type, const void* sample) {
  dds::TypeSupport support(static_cast<dds::TopicDataType*>(type.new_topic_data_type()));
  const uint32_t size = support->getSerializedSizeProvider(const_cast<void*>(sample))();
  eprosima::fastrtps::rtps::SerializedPayload_t payload(size);
  if (!support->serialize(const_cast<void*>(sample), &payload)) return {};
  return std::vector<uint8_t>(payload.data, payload.data + payload.length);
}

std::shared_ptr<void> deserialize_sample(const idl::TypeInfo& type, const std::vector<uint8_t>& bytes) {
  dds::TypeSupport support(static_cast<dds::TopicDataType*>(type.new_topic_data_type()));
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(bytes.size()));
  std::copy(bytes.begin(), bytes.end(), payload.data);
  payload.length = static_cast<uint32_t>(bytes.size());
  void* data = support->createData();
  const bool ok = guarded_deserialize(*support, &payload, data);  // as a reader decodes a sample
  if (!ok) {
    support->deleteData(data);
    return nullptr;
  }
  return std::shared_ptr<void>(data, [support](void* p) { support->deleteData(p); });
}

}  // namespace proxfusion
