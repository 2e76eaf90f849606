#include "proxfusion/common/executor.h"

namespace proxfusion {

void Executor::post(Task task) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopped_) return;
    tasks_.push_back(std::move(task));
  }
  wake_.notify_one();
}

Executor::TimerId Executor::every(std::chrono::nanoseconds period, Task fn) {
  std::lock_guard<std::mutex> lock(mutex_);
  const TimerId id = next_timer_id_++;
  timers_[id] = Timer{Clock::now() + period, period, std::move(fn)};
  wake_.notify_one();
  return id;
}

Executor::TimerId Executor::after(std::chrono::nanoseconds delay, Task fn) {
  std::lock_guard<std::mutex> lock(mutex_);
  const TimerId id = next_timer_id_++;
  timers_[id] = Timer{Clock::now() + delay, std::chrono::nanoseconds::zero(), std::move(fn)};
  wake_.notify_one();
  return id;
}

void Executor::cancel(TimerId id) {
  std::lock_guard<std::mutex> lock(mutex_);
  timers_.erase(id);
}

bool Executor::run_one(std::unique_lock<std::mutex>& lock) {
  if (!tasks_.empty()) {
    Task task = std::move(tasks_.front());
    tasks_.pop_front();
    lock.unlock();
    task();
    lock.lock();
    return true;
  }
  const auto now = Clock::now();
  for (auto it = timers_.begin(); it != timers_.end(); ++it) {
    if (it->second.due > now) continue;
    Task fn = it->second.fn;  // copy: the timer may be cancelled from inside fn
    if (it->second.period.count() > 0) {
      // Skip missed periods instead of bursting after a stall.
      while (it->second.due <= now) it->second.due += it->second.period;
    } else {
      timers_.erase(it);
    }
    lock.unlock();
    fn();
    lock.lock();
    return true;
  }
  return false;
}

bool Executor::spin_once(std::chrono::nanoseconds max_wait) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (stopped_) return false;
  if (!run_one(lock)) {
    auto deadline = Clock::now() + max_wait;
    for (const auto& [id, timer] : timers_) deadline = std::min(deadline, timer.due);
    wake_.wait_until(lock, deadline, [&] { return stopped_ || !tasks_.empty(); });
    if (stopped_) return false;
    run_one(lock);
  }
  // Drain what else is ready without waiting.
  while (!stopped_ && run_one(lock)) {
  }
  return !stopped_;
}

void Executor::spin() {
  while (spin_once(std::chrono::milliseconds(100))) {
  }
}

bool Executor::spin_until(const std::function<bool()>& done, std::chrono::nanoseconds timeout,
                          std::chrono::nanoseconds poll) {
  const auto deadline = Clock::now() + timeout;
  while (!done()) {
    const auto now = Clock::now();
    if (now >= deadline) return done();
    std::unique_lock<std::mutex> lock(mutex_);
    if (stopped_) return done();
    if (!run_one(lock)) {
      auto wake_at = std::min(deadline, Clock::now() + poll);
      for (const auto& [id, timer] : timers_) wake_at = std::min(wake_at, timer.due);
      wake_.wait_until(lock, wake_at, [&] { return stopped_ || !tasks_.empty(); });
    }
  }
  return true;
}

void Executor::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopped_ = true;
    tasks_.clear();
  }
  wake_.notify_all();
}

bool Executor::stopped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stopped_;
}

}  // namespace proxfusion
