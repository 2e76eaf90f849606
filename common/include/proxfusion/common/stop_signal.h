#pragma once
// Clean stop on SIGINT/SIGTERM. Construct first thing in main(), before any thread exists (DDS
// creates threads): it blocks both signals in the calling thread, so every thread created later
// inherits the mask, and a dedicated thread waits for them with sigwait() and runs the handlers
// there, outside signal context.
#include <atomic>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace proxfusion {

class StopSignal {
 public:
  StopSignal();
  ~StopSignal();
  StopSignal(const StopSignal&) = delete;
  StopSignal& operator=(const StopSignal&) = delete;

  /// Registers a handler; runs on the signal thread when SIGINT or SIGTERM arrives (or at once
  /// if one already has).
  void on_stop(std::function<void()> handler);
  bool received() const { return received_.load(); }
  /// Which signal arrived (0 if none).
  int signal_number() const { return signal_number_.load(); }

 private:
  void wait_loop();

  std::mutex mutex_;
  std::vector<std::function<void()>> handlers_;
  std::atomic<bool> received_{false};
  std::atomic<int> signal_number_{0};
  std::thread waiter_;
};

}  // namespace proxfusion
