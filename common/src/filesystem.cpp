#include "proxfusion/common/filesystem.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace proxfusion {

void make_dirs(const std::string& path) {
  std::string partial;
  for (size_t i = 0; i <= path.size(); ++i) {
    if ((i == path.size() || path[i] == '/') && !partial.empty()) {
      if (mkdir(partial.c_str(), 0755) != 0 && errno != EEXIST) {
        throw std::runtime_error("cannot create folder " + partial + ": " + std::strerror(errno));
      }
    }
    if (i < path.size()) partial.push_back(path[i]);
  }
  struct stat info {};
  if (stat(path.c_str(), &info) != 0 || !S_ISDIR(info.st_mode)) {
    throw std::runtime_error(path + " exists and is not a folder");
  }
}

std::string folder_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}

std::string env_or(const char* name, const std::string& fallback) {
  const char* value = std::getenv(name);
  return value && *value ? value : fallback;
}

std::string shared_data_dir() {
#ifdef PROXFUSION_SHARED_DATA_DIR
  return env_or("PROXFUSION_SHARED_DATA", PROXFUSION_SHARED_DATA_DIR);
#else
  return env_or("PROXFUSION_SHARED_DATA", "../shared/data");
#endif
}

std::string expand_shared_data(const std::string& path) {
  const std::string token = "${PROXFUSION_SHARED_DATA}";
  if (path.rfind(token, 0) == 0) return shared_data_dir() + path.substr(token.size());
  return path;
}

}  // namespace proxfusion
