#include "proxfusion/transport/node.h"

#include <deque>
#include <exception>

#include "proxfusion/common/log.h"

namespace proxfusion {
namespace {

// Bounded hand-over from middleware threads to the executor. Holds at most `depth` samples; when
// full, the oldest is dropped and counted. One drain task at a time is queued on the executor, and
// it runs one sample per task, so subscriptions take turns.
class Mailbox : public std::enable_shared_from_this<Mailbox> {
 public:
  Mailbox(Executor& executor, Counter& dropped, Counter& exceptions, std::string topic, size_t depth,
          std::function<void(const void*)> callback)
      : executor_(executor),
        dropped_(dropped),
        exceptions_(exceptions),
        topic_(std::move(topic)),
        depth_(depth == 0 ? 1 : depth),
        callback_(std::move(callback)) {}

  void push(std::shared_ptr<const void> sample) {
    bool schedule = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (samples_.size() >= depth_) {
        samples_.pop_front();
        dropped_.increment();
      }
      samples_.push_back(std::move(sample));
      if (!scheduled_) scheduled_ = schedule = true;
    }
    if (schedule) post_drain();
  }

 private:
  void post_drain() {
    std::weak_ptr<Mailbox> weak = weak_from_this();
    executor_.post([weak] {
      if (auto self = weak.lock()) self->drain_one();
    });
  }

  void drain_one() {
    std::shared_ptr<const void> sample;
    bool more = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (samples_.empty()) {
        scheduled_ = false;
        return;
      }
      sample = std::move(samples_.front());
      samples_.pop_front();
      more = !samples_.empty();
      if (!more) scheduled_ = false;
    }
    try {
      callback_(sample.get());
    } catch (const std::exception& error) {
      exceptions_.increment();
      PF_LOG_THROTTLED(Error, 5.0) << "callback for " << topic_ << " threw: " << error.what();
    } catch (...) {
      exceptions_.increment();
      PF_LOG_THROTTLED(Error, 5.0) << "callback for " << topic_ << " threw a non-exception";
    }
    if (more) post_drain();
  }

  Executor& executor_;
  Counter& dropped_;
  Counter& exceptions_;
  std::string topic_;
  size_t depth_;
  std::function<void(const void*)> callback_;
  std::mutex mutex_;
  std::deque<std::shared_ptr<const void>> samples_;
  bool scheduled_ = false;
};

// The reader as the caller holds it: the middleware reader first (so no more samples arrive),
// then the mailbox.
class MailboxReader : public detail::ReaderImpl {
 public:
  MailboxReader(std::shared_ptr<Mailbox> mailbox) : mailbox_(std::move(mailbox)) {}
  ~MailboxReader() override { inner_.reset(); }
  void set_inner(std::shared_ptr<detail::ReaderImpl> inner) { inner_ = std::move(inner); }
  size_t matched() const override { return inner_ ? inner_->matched() : 0; }

 private:
  std::shared_ptr<Mailbox> mailbox_;
  std::shared_ptr<detail::ReaderImpl> inner_;
};

}  // namespace

std::shared_ptr<detail::ReaderImpl> Node::subscribe_erased(const std::string& topic, const idl::TypeInfo& type,
                                                           const std::string& qos_profile,
                                                           std::function<void(const void*)> callback,
                                                           SubscribeOptions options) {
  auto mailbox = std::make_shared<Mailbox>(executor_, diagnostics_.counter("dropped/" + topic),
                                           diagnostics_.counter("callback_exceptions/" + topic), topic,
                                           options.queue_depth, std::move(callback));
  auto reader = std::make_shared<MailboxReader>(mailbox);
  std::weak_ptr<Mailbox> weak = mailbox;
  reader->set_inner(create_reader(topic, type, qos_profile, [weak](std::shared_ptr<const void> sample) {
    if (auto box = weak.lock()) box->push(std::move(sample));
  }));
  return reader;
}

}  // namespace proxfusion
