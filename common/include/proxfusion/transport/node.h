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
#include <functional>
#include <memory>
#include <string>

#include "proxfusion/common/diagnostics.h"
#include "proxfusion/common/executor.h"
#include "proxfusion_idl_types.h"

namespace proxfusion {

namespace detail {

class WriterImpl {
 public:
  virtual ~WriterImpl() = default;
  virtual bool write(const void* sample) = 0;
  virtual size_t matched() const = 0;
};

class ReaderImpl {
 public:
  virtual ~ReaderImpl() = default;
  virtual size_t matched() const = 0;
};

/// Called from middleware threads with a sample that the handler may keep.
using ErasedHandler = std::function<void(std::shared_ptr<const void>)>;
/// Deep copy of a sample of the topic's type (the fake transport copies on publish).
using ErasedCopy = std::shared_ptr<const void> (*)(const void*);

template <class T>
std::shared_ptr<const void> copy_sample(const void* sample) {
  return std::make_shared<T>(*static_cast<const T*>(sample));
}

}  // namespace detail

template <class T>
class Publisher {
 public:
  Publisher() = default;
  /// Sends one sample. False when the middleware refused it (counted by the caller if it cares).
  bool publish(const T& sample) const { return impl_ && impl_->write(&sample); }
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
    auto typed = [callback = std::move(callback)](const void* sample) { callback(*static_cast<const T*>(sample)); };
    return Subscription(subscribe_erased(topic, idl::type_info<T>(), qos_profile, std::move(typed), options));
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

  Executor& executor() { return executor_; }
  Diagnostics& diagnostics() { return diagnostics_; }

 protected:
  /// `copy` is null for erased writers (they are only used by the DDS transport).
  virtual std::shared_ptr<detail::WriterImpl> create_writer(const std::string& topic, const idl::TypeInfo& type,
                                                            const std::string& qos_profile,
                                                            detail::ErasedCopy copy) = 0;
  virtual std::shared_ptr<detail::ReaderImpl> create_reader(const std::string& topic, const idl::TypeInfo& type,
                                                            const std::string& qos_profile,
                                                            detail::ErasedHandler on_sample) = 0;

 private:
  Executor& executor_;
  Diagnostics& diagnostics_;
};

}  // namespace proxfusion
