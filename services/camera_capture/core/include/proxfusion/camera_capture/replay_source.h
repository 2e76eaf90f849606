#pragma once
// FrameSource over a ReplayFolder: a thread that loads and delivers one frame per period of the
// replay rate, stamped with the host clock at delivery (a replay stands in for a live device).
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "proxfusion/camera_capture/frame_source.h"
#include "proxfusion/camera_capture/replay.h"

namespace proxfusion::camera_capture {

struct ReplaySettings {
  std::string path;
  double rate_hz = 30.0;
  bool loop = true;
};

class ReplaySource : public FrameSource {
 public:
  /// Lists the folder and loads its first frame now, so a bad recording is a start-up error
  /// (std::runtime_error). Later unreadable frames are dropped as "replay/bad_frame".
  explicit ReplaySource(const ReplaySettings& settings);
  ~ReplaySource() override;

  void start(Callbacks callbacks) override;
  void stop() override;
  std::string describe() const override;

 private:
  void run();
  void shutdown();  // stop(), callable from the destructor without virtual dispatch

  ReplaySettings settings_;
  ReplayFolder folder_;
  Callbacks callbacks_;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
};

}  // namespace proxfusion::camera_capture
