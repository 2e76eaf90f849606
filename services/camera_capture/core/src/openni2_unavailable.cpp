// Built in place of openni2_source.cpp when the OpenNI2 development files are missing.
#include <stdexcept>

#include "proxfusion/camera_capture/openni2_source.h"

namespace proxfusion::camera_capture {

bool openni2_available() { return false; }

std::unique_ptr<FrameSource> make_openni2_source(const OpenNI2Settings&) {
  throw std::runtime_error(
      "source \"openni2\": this build has no OpenNI2 support (install libopenni2-dev and rebuild)");
}

}  // namespace proxfusion::camera_capture
