#include "proxfusion/transport/fake_node.h"

#include <stdexcept>

#include "proxfusion/transport/qos.h"

namespace proxfusion {

struct FakeBus::Reader : detail::ReaderImpl {
  FakeBus* bus = nullptr;
  std::string topic;
  detail::ErasedHandler handler;
  std::shared_ptr<const SampleCheck> check;  // null unless the reader reads in place
  size_t matched() const override;
};

namespace {
bool is_latched(const std::string& profile) { return profile == qos::kLatched || profile == qos::kLatchedLarge; }

// The check of a sample "in place" on the fake bus: what the test set, when it is asked.
class SettableCheck : public SampleCheck {
 public:
  explicit SettableCheck(std::shared_ptr<std::atomic<bool>> intact) : intact_(std::move(intact)) {}
  bool intact() const override { return intact_->load(); }

 private:
  std::shared_ptr<std::atomic<bool>> intact_;
};
}  // namespace

class FakeWriter : public detail::WriterImpl {
 public:
  FakeWriter(FakeBus& bus, std::string topic, detail::ErasedCopy copy, bool latch)
      : bus_(bus), topic_(std::move(topic)), copy_(copy), latch_(latch) {}
  ~FakeWriter() override {
    std::lock_guard<std::mutex> lock(bus_.mutex_);
    --bus_.topics_[topic_].writers;
  }
  bool write(const void* sample) override {
    if (!copy_) return false;  // erased writers need the DDS transport
    bus_.deliver(topic_, copy_(sample), latch_);
    return true;
  }
  size_t matched() const override {
    std::lock_guard<std::mutex> lock(bus_.mutex_);
    size_t count = 0;
    for (const auto& weak : bus_.topics_[topic_].readers) count += weak.expired() ? 0 : 1;
    return count;
  }

 private:
  FakeBus& bus_;
  std::string topic_;
  detail::ErasedCopy copy_;
  bool latch_;
};

size_t FakeBus::Reader::matched() const {
  std::lock_guard<std::mutex> lock(bus->mutex_);
  return bus->topics_[topic].writers;
}

FakeBus::TopicState& FakeBus::topic_state(const std::string& topic, const idl::TypeInfo& type) {
  TopicState& state = topics_[topic];
  if (state.type_name.empty()) state.type_name = type.dds_name;
  if (state.type_name != type.dds_name) {
    throw std::logic_error("topic " + topic + " carries " + state.type_name + ", not " + type.dds_name);
  }
  return state;
}

std::shared_ptr<detail::WriterImpl> FakeBus::add_writer(const std::string& topic, const idl::TypeInfo& type,
                                                        const std::string& qos_profile, detail::ErasedCopy copy) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++topic_state(topic, type).writers;
  return std::make_shared<FakeWriter>(*this, topic, copy, is_latched(qos_profile));
}

std::shared_ptr<detail::ReaderImpl> FakeBus::add_reader(const std::string& topic, const idl::TypeInfo& type,
                                                        const std::string& qos_profile, detail::ReaderOptions options,
                                                        detail::ErasedHandler handler) {
  auto reader = std::make_shared<Reader>();
  reader->bus = this;
  reader->topic = topic;
  reader->handler = std::move(handler);
  if (options.in_place) reader->check = std::make_shared<SettableCheck>(in_place_intact_);
  std::shared_ptr<const void> latched;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    TopicState& state = topic_state(topic, type);
    state.readers.push_back(reader);
    if (is_latched(qos_profile)) latched = state.latched;
  }
  if (latched) reader->handler({latched, reader->check});
  return reader;
}

void FakeBus::deliver(const std::string& topic, std::shared_ptr<const void> sample, bool latch) {
  std::vector<std::shared_ptr<Reader>> readers;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    TopicState& state = topics_[topic];
    ++published_[topic];
    if (latch) state.latched = sample;
    for (auto it = state.readers.begin(); it != state.readers.end();) {
      if (auto reader = it->lock()) {
        readers.push_back(std::move(reader));
        ++it;
      } else {
        it = state.readers.erase(it);
      }
    }
  }
  for (const auto& reader : readers) reader->handler({sample, reader->check});
}

size_t FakeBus::published_count(const std::string& topic) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = published_.find(topic);
  return it == published_.end() ? 0 : it->second;
}

}  // namespace proxfusion
