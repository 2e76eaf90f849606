#pragma once
// In-process transport with the same interface as DdsNode, for unit tests of adapters. Nodes that
// share a FakeBus see each other's samples. Publishing copies the sample to every matching
// subscription's mailbox at once (the subscriber's executor runs the callback). The "latched"
// profiles keep the last sample of each topic for late subscribers; every other profile is
// volatile. The fake does not model loss or keyed instances. subscribe_in_place() gets copies
// too; their checks say intact unless a test says otherwise (set_in_place_samples_intact).
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "proxfusion/transport/node.h"

namespace proxfusion {

class FakeBus {
 public:
  struct Reader;
  struct TopicState {
    std::string type_name;
    std::vector<std::weak_ptr<Reader>> readers;
    size_t writers = 0;
    std::shared_ptr<const void> latched;  // last sample of a latched writer
  };

  /// Throws std::logic_error when the topic already carries another type.
  std::shared_ptr<detail::WriterImpl> add_writer(const std::string& topic, const idl::TypeInfo& type,
                                                 const std::string& qos_profile, detail::ErasedCopy copy);
  std::shared_ptr<detail::ReaderImpl> add_reader(const std::string& topic, const idl::TypeInfo& type,
                                                 const std::string& qos_profile, detail::ReaderOptions options,
                                                 detail::ErasedHandler handler);
  /// What the checks of samples delivered in place answer from now on (true at first): false
  /// plays a writer that reused a sample before its reader was done with it.
  void set_in_place_samples_intact(bool intact) { in_place_intact_->store(intact); }
  /// Samples published on a topic so far (for tests).
  size_t published_count(const std::string& topic) const;

 private:
  friend class FakeWriter;
  TopicState& topic_state(const std::string& topic, const idl::TypeInfo& type);
  void deliver(const std::string& topic, std::shared_ptr<const void> sample, bool latch);

  mutable std::mutex mutex_;
  std::shared_ptr<std::atomic<bool>> in_place_intact_ = std::make_shared<std::atomic<bool>>(true);
  std::map<std::string, TopicState> topics_;
  std::map<std::string, size_t> published_;
};

class FakeNode : public Node {
 public:
  FakeNode(FakeBus& bus, Executor& executor, Diagnostics& diagnostics) : Node(executor, diagnostics), bus_(bus) {}

 protected:
  std::shared_ptr<detail::WriterImpl> create_writer(const std::string& topic, const idl::TypeInfo& type,
                                                    const std::string& qos_profile, detail::ErasedCopy copy) override {
    return bus_.add_writer(topic, type, qos_profile, copy);
  }
  std::shared_ptr<detail::ReaderImpl> create_reader(const std::string& topic, const idl::TypeInfo& type,
                                                    const std::string& qos_profile, detail::ReaderOptions options,
                                                    detail::ErasedHandler on_sample) override {
    return bus_.add_reader(topic, type, qos_profile, options, std::move(on_sample));
  }

 private:
  FakeBus& bus_;
};

}  // namespace proxfusion
