#pragma once
// What a worker thread waits on while callbacks on the executor thread fill it in: one mutex, one
// condition variable and a stop flag, so "wait until the arm reports the motion ended, or time
// out, or stop because the goal was cancelled" is one call instead of a hand-written loop.
//
//   Condition board;
//   board.update([&] { arm = state; });                      // executor thread
//   switch (board.wait(30.0, [&] { return arm.done; })) {    // worker thread, under the lock
//     case Condition::Wait::kReady: ...
//
// Conditions that change without an update() (a DDS reader matching) are polled: pass `poll`.
#include <chrono>
#include <condition_variable>
#include <mutex>

namespace proxfusion {

class Condition {
 public:
  enum class Wait { kReady, kTimedOut, kStopped };

  /// Runs `change` under the lock, then wakes every waiter.
  template <class Change>
  void update(Change&& change) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      change();
    }
    changed_.notify_all();
  }

  /// Waits until `ready()` (called under the lock) holds, `timeout_s` (wall) passes, or stop()
  /// is called; `ready` is checked first, so a condition that already holds returns kReady even
  /// when stopped. `poll` > 0 re-checks at least that often.
  template <class Ready>
  Wait wait(double timeout_s, Ready&& ready, std::chrono::milliseconds poll = std::chrono::milliseconds(0)) {
    std::unique_lock<std::mutex> lock(mutex_);
    return wait(lock, timeout_s, ready, poll);
  }
  template <class Ready>
  Wait wait(std::unique_lock<std::mutex>& lock, double timeout_s, Ready&& ready,
            std::chrono::milliseconds poll = std::chrono::milliseconds(0)) {
    const auto deadline =
        std::chrono::steady_clock::now() +
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(timeout_s));
    while (true) {
      if (ready()) return Wait::kReady;
      if (stopped_) return Wait::kStopped;
      const auto now = std::chrono::steady_clock::now();
      if (now >= deadline) return Wait::kTimedOut;
      const auto until = poll.count() > 0 ? std::min(deadline, now + poll) : deadline;
      changed_.wait_until(lock, until);
    }
  }

  /// Makes every wait (now and later) return kStopped, until resume().
  void stop() {
    update([&] { stopped_ = true; });
  }
  void resume() {
    update([&] { stopped_ = false; });
  }

  /// For reading what callbacks wrote: std::lock_guard<std::mutex> lock(board.mutex()).
  std::mutex& mutex() { return mutex_; }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  bool stopped_ = false;
};

}  // namespace proxfusion
