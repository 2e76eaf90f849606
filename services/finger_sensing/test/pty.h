#pragma once
// A pseudo-terminal standing in for the sensor board in tests.
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <cstdio>
#include <stdexcept>
#include <string>

namespace proxfusion::finger_sensing::testing {

/// One pseudo-terminal: the test writes into the master as the board would; the link opens the
/// slave through `link_path`, a symlink the test re-points when the "device" comes back.
class Pty {
 public:
  explicit Pty(const std::string& link_path) : link_path_(link_path) {
    char name[128];
    if (openpty(&master_, &slave_, name, nullptr, nullptr) != 0) throw std::runtime_error("openpty failed");
    termios tio{};
    tcgetattr(slave_, &tio);
    cfmakeraw(&tio);
    tcsetattr(slave_, TCSANOW, &tio);
    slave_path_ = name;
    const std::string tmp = link_path_ + ".new";
    std::remove(tmp.c_str());
    if (symlink(slave_path_.c_str(), tmp.c_str()) != 0 || std::rename(tmp.c_str(), link_path_.c_str()) != 0) {
      throw std::runtime_error("cannot link " + link_path_);
    }
  }
  ~Pty() {
    close_slave();
    unplug();
  }
  /// After the link has opened its own slave descriptor, ours must go, so that closing the
  /// master hangs the link up.
  void close_slave() {
    if (slave_ >= 0) close(slave_);
    slave_ = -1;
  }
  /// The device disappears.
  void unplug() {
    if (master_ < 0) return;
    close(master_);
    master_ = -1;
    std::remove(link_path_.c_str());
  }
  void write_text(const std::string& text) {
    size_t done = 0;
    while (done < text.size()) {
      const ssize_t n = ::write(master_, text.data() + done, text.size() - done);
      if (n <= 0) throw std::runtime_error("pty write failed");
      done += static_cast<size_t>(n);
    }
  }

 private:
  std::string link_path_;
  std::string slave_path_;
  int master_ = -1;
  int slave_ = -1;
};

}  // namespace proxfusion::finger_sensing::testing
