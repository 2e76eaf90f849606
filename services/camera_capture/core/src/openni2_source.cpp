#include "proxfusion/camera_capture/openni2_source.h"

#include <OpenNI.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace proxfusion::camera_capture {

namespace {

// OpenNI2's last error, on one line.
std::string extended_error() {
  std::string text = openni::OpenNI::getExtendedError();
  for (char& c : text) {
    if (c == '\n' || c == '\t' || c == '\r') c = ' ';
  }
  const size_t first = text.find_first_not_of(' '), last = text.find_last_not_of(' ');
  return first == std::string::npos ? std::string() : text.substr(first, last - first + 1);
}

std::string error_text(const char* what) { return std::string(what) + ": " + extended_error(); }

// The supported mode of `stream` with this size, rate and pixel format; throws listing the
// offered ones otherwise.
openni::VideoMode pick_mode(openni::VideoStream& stream, const OpenNI2Settings& s, openni::PixelFormat format,
                            const char* name) {
  const openni::Array<openni::VideoMode>& modes = stream.getSensorInfo().getSupportedVideoModes();
  std::ostringstream offered;
  for (int i = 0; i < modes.getSize(); ++i) {
    const openni::VideoMode& m = modes[i];
    if (m.getResolutionX() == static_cast<int>(s.width) && m.getResolutionY() == static_cast<int>(s.height) &&
        m.getFps() == static_cast<int>(s.fps) && m.getPixelFormat() == format) {
      return m;
    }
    offered << " " << m.getResolutionX() << "x" << m.getResolutionY() << "@" << m.getFps() << "/fmt"
            << m.getPixelFormat();
  }
  throw std::runtime_error(std::string("OpenNI2 ") + name + " stream has no mode " + std::to_string(s.width) + "x" +
                           std::to_string(s.height) + "@" + std::to_string(s.fps) + "; offered:" + offered.str());
}

class OpenNI2Source : public FrameSource {
 public:
  explicit OpenNI2Source(const OpenNI2Settings& settings) : settings_(settings) {
    if (openni::OpenNI::initialize() != openni::STATUS_OK) throw std::runtime_error(error_text("OpenNI2 initialize"));
    initialized_ = true;
    try {
      open();
    } catch (...) {
      close();
      throw;
    }
  }
  ~OpenNI2Source() override {
    shutdown();
    close();
  }

  void start(Callbacks callbacks) override {
    callbacks_ = std::move(callbacks);
    if (color_.start() != openni::STATUS_OK) throw std::runtime_error(error_text("OpenNI2 colour stream start"));
    if (depth_.start() != openni::STATUS_OK) throw std::runtime_error(error_text("OpenNI2 depth stream start"));
    running_ = true;
    thread_ = std::thread([this] { run(); });
  }

  void stop() override { shutdown(); }

  std::string describe() const override { return "openni2 " + uri_; }

 private:
  void shutdown() {
    running_ = false;
    if (thread_.joinable()) thread_.join();
    if (color_.isValid()) color_.stop();
    if (depth_.isValid()) depth_.stop();
  }

  void open() {
    const char* uri = settings_.device_uri.empty() ? openni::ANY_DEVICE : settings_.device_uri.c_str();
    if (device_.open(uri) != openni::STATUS_OK) {
      throw std::runtime_error(
          "no OpenNI2 device" +
          (settings_.device_uri.empty() ? std::string(" connected") : " at '" + settings_.device_uri + "'") + " (" +
          extended_error() + ")");
    }
    uri_ = device_.getDeviceInfo().getUri();
    if (color_.create(device_, openni::SENSOR_COLOR) != openni::STATUS_OK) {
      throw std::runtime_error(error_text("OpenNI2 device has no colour stream"));
    }
    if (depth_.create(device_, openni::SENSOR_DEPTH) != openni::STATUS_OK) {
      throw std::runtime_error(error_text("OpenNI2 device has no depth stream"));
    }
    if (color_.setVideoMode(pick_mode(color_, settings_, openni::PIXEL_FORMAT_RGB888, "colour")) != openni::STATUS_OK ||
        depth_.setVideoMode(pick_mode(depth_, settings_, openni::PIXEL_FORMAT_DEPTH_1_MM, "depth")) !=
            openni::STATUS_OK) {
      throw std::runtime_error(error_text("OpenNI2 setVideoMode"));
    }
    color_.setMirroringEnabled(false);
    depth_.setMirroringEnabled(false);
    if (settings_.register_depth_to_color) {
      if (!device_.isImageRegistrationModeSupported(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR) ||
          device_.setImageRegistrationMode(openni::IMAGE_REGISTRATION_DEPTH_TO_COLOR) != openni::STATUS_OK) {
        throw std::runtime_error(error_text("OpenNI2 device cannot register depth to colour"));
      }
    }
    device_.setDepthColorSyncEnabled(true);  // best effort: pairing below does not rely on it
    if (settings_.intrinsics) {
      intrinsics_ = *settings_.intrinsics;
    } else {
      // Pinhole from the reported field of view, principal point at the image centre.
      intrinsics_.width = settings_.width;
      intrinsics_.height = settings_.height;
      intrinsics_.fx = settings_.width / (2.0 * std::tan(color_.getHorizontalFieldOfView() / 2.0));
      intrinsics_.fy = settings_.height / (2.0 * std::tan(color_.getVerticalFieldOfView() / 2.0));
      intrinsics_.cx = (settings_.width - 1) / 2.0;
      intrinsics_.cy = (settings_.height - 1) / 2.0;
    }
    intrinsics_.depth_scale = 0.001;
    const std::string problem = validate(intrinsics_);
    if (!problem.empty()) throw std::runtime_error("OpenNI2 intrinsics: " + problem);
  }

  void close() {
    if (color_.isValid()) color_.destroy();
    if (depth_.isValid()) depth_.destroy();
    if (device_.isValid()) device_.close();
    if (initialized_) openni::OpenNI::shutdown();
    initialized_ = false;
  }

  void run() {
    openni::VideoStream* streams[] = {&color_, &depth_};
    openni::VideoFrameRef color_frame, depth_frame;
    uint64_t color_ts = 0, depth_ts = 0, emitted_color = 0, emitted_depth = 0;
    const uint64_t max_skew_us = static_cast<uint64_t>(settings_.max_pair_skew_s * 1e6);
    uint32_t sequence = 0;
    while (running_) {
      int ready = -1;
      if (openni::OpenNI::waitForAnyStream(streams, 2, &ready, 200) != openni::STATUS_OK) continue;
      if (ready == 0 && color_.readFrame(&color_frame) == openni::STATUS_OK) color_ts = color_frame.getTimestamp();
      if (ready == 1 && depth_.readFrame(&depth_frame) == openni::STATUS_OK) depth_ts = depth_frame.getTimestamp();
      if (!color_frame.isValid() || !depth_frame.isValid()) continue;
      if (color_ts == emitted_color || depth_ts == emitted_depth) continue;  // wait for a new pair
      const uint64_t skew = color_ts > depth_ts ? color_ts - depth_ts : depth_ts - color_ts;
      if (skew > max_skew_us) continue;  // the older of the two will be replaced by its next frame
      emitted_color = color_ts;
      emitted_depth = depth_ts;
      SourceFrame frame;
      frame.stamp = wall_now_ns();
      frame.sequence = sequence++;
      frame.intrinsics = intrinsics_;
      frame.origin = uri_;
      if (!copy(color_frame, CV_8UC3, 3, frame.images.color) || !copy(depth_frame, CV_16UC1, 2, frame.images.depth)) {
        if (callbacks_.on_drop) callbacks_.on_drop("openni2/bad_frame", "frame size differs from the configured mode");
        continue;
      }
      if (callbacks_.on_frame) callbacks_.on_frame(std::move(frame));
    }
  }

  bool copy(const openni::VideoFrameRef& in, int type, int bytes_per_pixel, cv::Mat& out) const {
    if (in.getWidth() != static_cast<int>(intrinsics_.width) ||
        in.getHeight() != static_cast<int>(intrinsics_.height)) {
      return false;
    }
    out.create(in.getHeight(), in.getWidth(), type);
    const auto* data = static_cast<const uint8_t*>(in.getData());
    const size_t row = static_cast<size_t>(in.getWidth()) * static_cast<size_t>(bytes_per_pixel);
    for (int y = 0; y < in.getHeight(); ++y) {
      std::memcpy(out.ptr(y), data + static_cast<size_t>(y) * static_cast<size_t>(in.getStrideInBytes()), row);
    }
    return true;
  }

  OpenNI2Settings settings_;
  Intrinsics intrinsics_;
  bool initialized_ = false;
  openni::Device device_;
  openni::VideoStream color_, depth_;
  std::string uri_;
  Callbacks callbacks_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace

bool openni2_available() { return true; }

std::unique_ptr<FrameSource> make_openni2_source(const OpenNI2Settings& settings) {
  return std::make_unique<OpenNI2Source>(settings);
}

}  // namespace proxfusion::camera_capture
