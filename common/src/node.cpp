#include "proxfusion/transport/node.h"

#include <deque>
#include <exception>

#include "proxfusion/common/log.h"

namespace proxfusion {
namespace {

// The check of a copied sample: nothing else writes into it.
class CopyIsIntact : public SampleCheck {
 public:
  bool intact() const override { return true; }
};

const SampleCheck& check_of(const detail::ErasedSample& sample) {
  static const CopyIsIntact copy;
  return sample.check ? *sample.check : copy;
}

// Runs a subscription's callback; what it throws is counted and logged, never passed on (to the
// executor, or to the middleware's thread).
void run_callback(const detail::CheckedCallback& callback, const detail::ErasedSample& sample, Counter& exceptions,
                  const std::string& topic) {
  try {
    callback(sample.data.get(), check_of(sample));
  } catch (const std::exception& error) {
    exceptions.increment();
    PF_LOG_THROTTLED(Error, 5.0) << "callback for " << topic << " threw: " << error.what();
  } catch (...) {
    exceptions.increment();
    PF_LOG_THROTTLED(Error, 5.0) << "callback for " << topic << " threw a non-exception";
  }
}

// Bounded hand-over from middleware threads to the executor. Holds at most `depth` samples; when
// full, the oldest is dropped and counted. One drain task at a time is queued on the executor, and
// it runs one sample per task, so subscriptions take turns.
class Mailbox : public std::enable_shared_from_this<Mailbox> {
 public:
  Mailbox(Executor& executor, Counter& dropped, Counter& exceptions, std::string topic, size_t depth,
          detail::CheckedCallback callback)
      : executor_(executor),
        dropped_(dropped),
        exceptions_(exceptions),
        topic_(std::move(topic)),
        depth_(depth == 0 ? 1 : depth),
        callback_(std::move(callback)) {}

  // A lent sample waits here with its loan: the writer may reuse it meanwhile, which its check
  // tells the callback.
  void push(detail::ErasedSample sample) {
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
    detail::ErasedSample sample;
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
    run_callback(callback_, sample, exceptions_, topic_);
    sample = {};  // a loan goes back before the next sample is taken from the mailbox
    if (more) post_drain();
  }

  Executor& executor_;
  Counter& dropped_;
  Counter& exceptions_;
  std::string topic_;
  size_t depth_;
  detail::CheckedCallback callback_;
  std::mutex mutex_;
  std::deque<detail::ErasedSample> samples_;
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
  auto checked = [callback = std::move(callback)](const void* sample, const SampleCheck&) { callback(sample); };
  return subscribe_checked(topic, type, qos_profile, std::move(checked), options, {});
}

std::shared_ptr<detail::ReaderImpl> Node::subscribe_checked(const std::string& topic, const idl::TypeInfo& type,
                                                            const std::string& qos_profile,
                                                            detail::CheckedCallback callback, SubscribeOptions options,
                                                            detail::ReaderOptions reader_options) {
  Counter& exceptions = diagnostics_.counter("callback_exceptions/" + topic);
  if (options.on_middleware_thread) {
    return create_reader(topic, type, qos_profile, reader_options,
                         [callback = std::move(callback), &exceptions, topic](detail::ErasedSample sample) {
                           run_callback(callback, sample, exceptions, topic);
                         });
  }
  auto mailbox = std::make_shared<Mailbox>(executor_, diagnostics_.counter("dropped/" + topic), exceptions, topic,
                                           options.queue_depth, std::move(callback));
  auto reader = std::make_shared<MailboxReader>(mailbox);
  std::weak_ptr<Mailbox> weak = mailbox;
  reader->set_inner(create_reader(topic, type, qos_profile, reader_options, [weak](detail::ErasedSample sample) {
    if (auto box = weak.lock()) box->push(std::move(sample));
  }));
  return reader;
}

}  // namespace proxfusion
