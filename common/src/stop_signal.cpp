#include "proxfusion/common/stop_signal.h"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

namespace proxfusion {
namespace {

sigset_t stop_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGUSR2);  // internal: wakes the waiter when the StopSignal is destroyed
  return set;
}

}  // namespace

StopSignal::StopSignal() {
  sigset_t set = stop_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  waiter_ = std::thread([this] { wait_loop(); });
}

StopSignal::~StopSignal() {
  pthread_kill(waiter_.native_handle(), SIGUSR2);
  waiter_.join();
}

void StopSignal::wait_loop() {
  sigset_t set = stop_signals();
  int number = 0;
  sigwait(&set, &number);
  if (number == SIGUSR2) return;
  signal_number_.store(number);
  std::vector<std::function<void()>> handlers;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    received_.store(true);
    handlers = handlers_;
  }
  for (auto& handler : handlers) handler();
  // A second SIGINT/SIGTERM while the clean stop is under way means "now": exit at once.
  sigwait(&set, &number);
  if (number != SIGUSR2) _exit(128 + number);
}

void StopSignal::on_stop(std::function<void()> handler) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!received_.load()) {
      handlers_.push_back(std::move(handler));
      return;
    }
  }
  handler();
}

}  // namespace proxfusion
