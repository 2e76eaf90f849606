#include "proxfusion/camera_capture/replay_source.h"

#include <chrono>
#include <stdexcept>

namespace proxfusion::camera_capture {

ReplaySource::ReplaySource(const ReplaySettings& settings) : settings_(settings), folder_(settings.path) {
  if (!(settings.rate_hz > 0.0)) throw std::runtime_error("replay rate must be positive");
  folder_.load(0);  // a recording whose first frame is unreadable is a start-up error
}

ReplaySource::~ReplaySource() { shutdown(); }

void ReplaySource::start(Callbacks callbacks) {
  callbacks_ = std::move(callbacks);
  thread_ = std::thread([this] { run(); });
}

void ReplaySource::stop() { shutdown(); }

void ReplaySource::shutdown() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::string ReplaySource::describe() const {
  return "replay " + folder_.path() + " (" + std::to_string(folder_.size()) + " frames at " +
         std::to_string(settings_.rate_hz) + " Hz" + (settings_.loop ? ", looping)" : ")");
}

void ReplaySource::run() {
  using Clock = std::chrono::steady_clock;
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / settings_.rate_hz));
  auto due = Clock::now();
  uint32_t sequence = 0;
  for (size_t index = 0;; ++index) {
    if (index == folder_.size()) {
      if (!settings_.loop) return;
      index = 0;
    }
    {
      // Paced on the steady clock: a device emulation, not a behaviour that waits for the world.
      std::unique_lock<std::mutex> lock(mutex_);
      if (wake_.wait_until(lock, due, [this] { return stopping_; })) return;
    }
    due += period;
    if (Clock::now() > due + 5 * period) due = Clock::now();  // fell far behind (slow disk): do not burst
    SourceFrame frame;
    try {
      frame = folder_.load(index);
    } catch (const std::exception& error) {
      if (callbacks_.on_drop) callbacks_.on_drop("replay/bad_frame", error.what());
      continue;
    }
    frame.sequence = sequence++;
    frame.stamp = wall_now_ns();
    if (callbacks_.on_frame) callbacks_.on_frame(std::move(frame));
  }
}

}  // namespace proxfusion::camera_capture
