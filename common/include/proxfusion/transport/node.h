#pragma once
// The typed publish/subscribe interface every service uses. Two implementations: DdsNode (Fast
// DDS, dds_node.h) and FakeNode (in-process, fake_node.h, for unit tests). No DDS header here.
//
//   proxfusion::Executor executor;
//   auto node = proxfusion::make_dds_node(options, executor);
//   auto pub = node->advertise<sensor_msgs::msg::Image>("rt/camera/color/image_raw", qos::kSensorLarge);
//   auto sub = node->subscribe<sensor_msgs::msg::Image>("rt/camera/color/image_raw", qos::kSensorLarge,
//                                                      [](const sensor_msgs::msg::Image& image) {...});
//   executor.spin();   // callbacks run here, on the service's own thread
//
// Samples cross from middleware threads to the executor through a bounded mailbox per
// subscription; when a mailbox is full the oldest sample is dropped and counted on the node's
// diagnostics as "dropped/<topic>", so a slow consumer sees the latest data and says so.
//
// subscribe_in_place() reads a plain type where the middleware holds it (over Fast DDS with
// data-sharing: in the writer's pool in shared memory), without a copy; the callback gets a
// SampleCheck to ask, after reading, whether the writer has since reused that memory.
#include <functional>
#include <memory>
#include <string>
#include <utility>

#include "proxfusion/common/diagnostics.h"
#include "proxfusion/common/executor.h"
#include "proxfusion_idl_types.h"

namespace proxfusion {

/// Whether a sample read in place is still the one that was delivered.
class SampleCheck {
 public:
  virtual ~SampleCheck() = default;
  /// False once the writer has reused the sample's memory for a newer sample (the reader held it
  /// longer than the writer's pool lasts): what was read from it may be torn, and the reader drops
  /// it. Ask after reading what you need, not before. Always true for a copy.
  virtual bool intact() const = 0;
};

namespace detail {

class WriterImpl {
 public:
  virtual ~WriterImpl() = default;
  virtual bool write(const void* sample) = 0;
  virtual size_t matched() const = 0;
  /// A sample in the middleware's own memory (for a plain type over Fast DDS: the writer's pool,
  /// in shared memory when data-sharing is on), or null when this writer cannot lend one.
  virtual void* loan() { return nullptr; }
  /// Publishes a sample from loan(); the loan is over either way.
  virtual bool write_loan(void* /*sample*/) { return false; }
  /// Gives back a sample from loan() unpublished.
  virtual void discard_loan(void* /*sample*/) {}
};

class ReaderImpl {
 public:
  virtual ~ReaderImpl() = default;
  virtual size_t matched() const = 0;
};

/// A sample on its way from a reader to its subscription. `check` is null for a copy (always
/// intact); for a sample lent by the middleware, `data`'s deleter gives the loan back.
struct ErasedSample {
  std::shared_ptr<const void> data;
  std::shared_ptr<const SampleCheck> check;
};
/// Called from middleware threads with a sample that the handler may keep.
using ErasedHandler = std::function<void(ErasedSample)>;
struct ReaderOptions {
  /// Lend samples where the middleware holds them instead of copying them out (plain types only;
  /// other types, and transports that cannot lend, copy as usual and give no check).
  bool in_place = false;
};
/// A subscription's callback, with the check of the sample it is given.
using CheckedCallback = std::function<void(const void*, const SampleCheck&)>;
/// Deep copy of a sample of the topic's type (the fake transport copies on publish).
using ErasedCopy = std::shared_ptr<const void> (*)(const void*);

template <class T>
std::shared_ptr<const void> copy_sample(const void* sample) {
  return std::make_shared<T>(*static_cast<const T*>(sample));
}

}  // namespace detail

template <class T>
class Publisher;

/// A sample to fill in place and publish without a copy: the writer's own memory when the
/// transport can lend it (a plain type over Fast DDS: with data-sharing, the shared memory a
/// reader on this host reads from), otherwise a sample on the heap that publish() copies. Not
/// initialised when lent: every member the reader needs must be written. Move-only; dropping it
/// unpublished gives it back.
template <class T>
class LoanedSample {
 public:
  LoanedSample() = default;
  LoanedSample(LoanedSample&& other) noexcept { *this = std::move(other); }
  LoanedSample& operator=(LoanedSample&& other) noexcept {
    if (this != &other) {
      release();
      writer_ = std::move(other.writer_);
      sample_ = std::exchange(other.sample_, nullptr);
      lent_ = other.lent_;
      owned_ = std::move(other.owned_);
    }
    return *this;
  }
  LoanedSample(const LoanedSample&) = delete;
  LoanedSample& operator=(const LoanedSample&) = delete;
  ~LoanedSample() { release(); }

  T& operator*() const { return *sample_; }
  T* operator->() const { return sample_; }
  T* get() const { return sample_; }
  explicit operator bool() const { return sample_ != nullptr; }
  /// True when the sample is the middleware's memory (no copy on publish).
  bool lent() const { return lent_; }

 private:
  friend class Publisher<T>;
  void release() {
    if (sample_ && lent_ && writer_) writer_->discard_loan(sample_);
    sample_ = nullptr;
    owned_.reset();
    writer_.reset();
  }
  std::shared_ptr<detail::WriterImpl> writer_;
  T* sample_ = nullptr;
  bool lent_ = false;
  std::unique_ptr<T> owned_;
};

template <class T>
class Publisher {
 public:
  Publisher() = default;
  /// Sends one sample. False when the middleware refused it (counted by the caller if it cares).
  bool publish(const T& sample) const { return impl_ && impl_->write(&sample); }
  /// A sample to fill and hand to publish(LoanedSample&&): see LoanedSample. Empty (false) only
  /// when this publisher is.
  LoanedSample<T> loan() const {
    LoanedSample<T> sample;
    if (!impl_) return sample;
    sample.writer_ = impl_;
    if (void* lent = impl_->loan()) {
      sample.sample_ = static_cast<T*>(lent);
      sample.lent_ = true;
    } else {
      sample.owned_ = std::make_unique<T>();
      sample.sample_ = sample.owned_.get();
    }
    return sample;
  }
  /// Publishes a loaned sample (without a copy when it was lent); `sample` is empty afterwards.
  bool publish(LoanedSample<T>&& sample) const {
    if (!impl_ || !sample) return false;
    bool ok = false;
    if (sample.lent_) {
      ok = impl_->write_loan(sample.sample_);
      sample.sample_ = nullptr;  // the middleware's again, published or not
    } else {
      ok = impl_->write(sample.sample_);
    }
    sample.release();
    return ok;
  }
  /// Readers currently matched (for "publish only when someone subscribes").
  size_t matched_subscribers() const { return impl_ ? impl_->matched() : 0; }
  explicit operator bool() const { return static_cast<bool>(impl_); }

 private:
  friend class Node;
  explicit Publisher(std::shared_ptr<detail::WriterImpl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<detail::WriterImpl> impl_;
};

/// Keeps a subscription alive; destroying (or reset()) unsubscribes.
class Subscription {
 public:
  Subscription() = default;
  size_t matched_publishers() const { return impl_ ? impl_->matched() : 0; }
  void reset() { impl_.reset(); }
  explicit operator bool() const { return static_cast<bool>(impl_); }

 private:
  friend class Node;
  explicit Subscription(std::shared_ptr<detail::ReaderImpl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<detail::ReaderImpl> impl_;
};

struct SubscribeOptions {
  /// Samples held for the executor; beyond it the oldest is dropped and counted.
  size_t queue_depth = 16;
  /// Run the callback on the middleware's thread as the sample arrives, with no mailbox and no
  /// hand-over to the executor (so no queue_depth, and no drop counts). Only for a callback that
  /// shares no state with the executor's (a recorder, a bridge, a benchmark): services keep the
  /// default, so that all their callbacks run on one thread.
  bool on_middleware_thread = false;
};

class Node {
 public:
  Node(Executor& executor, Diagnostics& diagnostics) : executor_(executor), diagnostics_(diagnostics) {}
  virtual ~Node() = default;
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  template <class T>
  Publisher<T> advertise(const std::string& topic, const std::string& qos_profile) {
    return Publisher<T>(create_writer(topic, idl::type_info<T>(), qos_profile, &detail::copy_sample<T>));
  }

  /// `callback` runs on the executor's thread. It must not throw: a service drops, counts and
  /// logs bad input itself (an exception escaping a callback is caught, counted as
  /// "callback_exceptions/<topic>" and logged).
  template <class T>
  Subscription subscribe(const std::string& topic, const std::string& qos_profile,
                         std::function<void(const T&)> callback, SubscribeOptions options = {}) {
    auto typed = [callback = std::move(callback)](const void* sample, const SampleCheck&) {
      callback(*static_cast<const T*>(sample));
    };
    return Subscription(subscribe_checked(topic, idl::type_info<T>(), qos_profile, std::move(typed), options, {}));
  }

  /// As subscribe(), but the sample is the middleware's own memory when it can lend it (a plain
  /// type over Fast DDS: with data-sharing, the writer's pool in shared memory, so no copy at
  /// all), given back when the callback returns. The writer does not wait for readers: call
  /// `check.intact()` after reading what you need from the sample, and drop what you read when it
  /// is false. Where the transport cannot lend (another host, a non-plain type, the fake
  /// transport) the sample is a copy, as with subscribe(), and always intact.
  template <class T>
  Subscription subscribe_in_place(const std::string& topic, const std::string& qos_profile,
                                  std::function<void(const T&, const SampleCheck&)> callback,
                                  SubscribeOptions options = {}) {
    auto typed = [callback = std::move(callback)](const void* sample, const SampleCheck& check) {
      callback(*static_cast<const T*>(sample), check);
    };
    detail::ReaderOptions reader;
    reader.in_place = true;
    return Subscription(subscribe_checked(topic, idl::type_info<T>(), qos_profile, std::move(typed), options, reader));
  }

  /// Untyped forms, for tools that handle every type (proxfusion echo, the contract tests).
  std::shared_ptr<detail::WriterImpl> advertise_erased(const std::string& topic, const idl::TypeInfo& type,
                                                       const std::string& qos_profile) {
    return create_writer(topic, type, qos_profile, nullptr);
  }
  std::shared_ptr<detail::ReaderImpl> subscribe_erased(const std::string& topic, const idl::TypeInfo& type,
                                                       const std::string& qos_profile,
                                                       std::function<void(const void*)> callback,
                                                       SubscribeOptions options = {});
  std::shared_ptr<detail::ReaderImpl> subscribe_checked(const std::string& topic, const idl::TypeInfo& type,
                                                        const std::string& qos_profile,
                                                        detail::CheckedCallback callback, SubscribeOptions options,
                                                        detail::ReaderOptions reader_options);

  Executor& executor() { return executor_; }
  Diagnostics& diagnostics() { return diagnostics_; }

 protected:
  /// `copy` is null for erased writers (they are only used by the DDS transport).
  virtual std::shared_ptr<detail::WriterImpl> create_writer(const std::string& topic, const idl::TypeInfo& type,
                                                            const std::string& qos_profile,
                                                            detail::ErasedCopy copy) = 0;
  virtual std::shared_ptr<detail::ReaderImpl> create_reader(const std::string& topic, const idl::TypeInfo& type,
                                                            const std::string& qos_profile,
                                                            detail::ReaderOptions options,
                                                            detail::ErasedHandler on_sample) = 0;

 private:
  Executor& executor_;
  Diagnostics& diagnostics_;
};

}  // namespace proxfusion
