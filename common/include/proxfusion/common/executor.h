#pragma once
// The service's own thread of work. Middleware threads only hand samples over (post); every
// callback, timer and sample handler of a service runs on the thread that calls spin(), so
// service code needs no locks of its own.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>

namespace proxfusion {

class Executor {
 public:
  using Task = std::function<void()>;
  using Clock = std::chrono::steady_clock;
  using TimerId = uint64_t;

  /// Queues a task; callable from any thread. Tasks posted after stop() are discarded.
  void post(Task task);
  /// Calls `fn` every `period` (steady clock) on the executor thread, first after one period.
  TimerId every(std::chrono::nanoseconds period, Task fn);
  /// Calls `fn` once, after `delay`.
  TimerId after(std::chrono::nanoseconds delay, Task fn);
  void cancel(TimerId id);

  /// Runs tasks and timers until stop() is called.
  void spin();
  /// Runs what is ready, waiting at most `max_wait` for something to become ready. Returns false
  /// once stopped.
  bool spin_once(std::chrono::nanoseconds max_wait);
  /// Runs tasks and timers until `done()` returns true or `timeout` passes or stop() is called.
  /// done() is checked after every task and at least every `poll` (for conditions on state that
  /// changes without a task, e.g. DDS matching). Returns done().
  bool spin_until(const std::function<bool()>& done, std::chrono::nanoseconds timeout,
                  std::chrono::nanoseconds poll = std::chrono::milliseconds(10));

  /// Makes spin() return; callable from any thread (including a signal-waiting thread).
  void stop();
  bool stopped() const;

 private:
  struct Timer {
    Clock::time_point due;
    std::chrono::nanoseconds period;  // zero: one shot
    Task fn;
  };
  // Runs at most one ready task or timer; returns false if nothing was ready.
  bool run_one(std::unique_lock<std::mutex>& lock);

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Task> tasks_;
  std::map<TimerId, Timer> timers_;
  TimerId next_timer_id_ = 1;
  bool stopped_ = false;
};

}  // namespace proxfusion
