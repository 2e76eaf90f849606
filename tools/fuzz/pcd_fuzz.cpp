// libFuzzer target: bytes as a PCD file, through the check and, when it accepts them, through
// PCL's reader as perception's load_pcd calls it. Any crash or sanitizer report is a bug of the
// check (PCL must never see a file it cannot read safely).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "proxfusion/common/pcd_header.h"
#include "proxfusion/perception/pcd_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    proxfusion::check_pcd_bytes(bytes, "fuzz.pcd");
  } catch (const std::runtime_error&) {
    return 0;
  }
  static const std::string path = "/tmp/proxfusion_pcd_fuzz_" + std::to_string(getpid()) + ".pcd";
  if (FILE* file = std::fopen(path.c_str(), "wb")) {
    std::fwrite(bytes.data(), 1, bytes.size(), file);
    std::fclose(file);
  }
  try {
    (void)proxfusion::perception::load_pcd(path);
  } catch (const std::exception&) {
  }
  return 0;
}
