#include "proxfusion/calibration/state_store.h"

#include <fcntl.h>
#include <google/protobuf/text_format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace proxfusion::calibration {

namespace {

void make_dirs(const std::string& path) {
  std::string partial;
  for (size_t i = 0; i <= path.size(); ++i) {
    if ((i == path.size() || path[i] == '/') && !partial.empty()) mkdir(partial.c_str(), 0755);
    if (i < path.size()) partial.push_back(path[i]);
  }
}

std::string folder_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? "." : path.substr(0, slash);
}

}  // namespace

StateStore::LoadStatus StateStore::load(pb::CalibrationState* state, std::string* why) const {
  std::ifstream in(path_);
  if (!in) return LoadStatus::kMissing;
  std::ostringstream text;
  text << in.rdbuf();
  state->Clear();
  if (google::protobuf::TextFormat::ParseFromString(text.str(), state)) return LoadStatus::kLoaded;
  state->Clear();
  const std::string aside = path_ + ".corrupt-" + std::to_string(std::time(nullptr));
  std::rename(path_.c_str(), aside.c_str());
  if (why) *why = path_ + " does not parse; moved to " + aside;
  return LoadStatus::kCorruptMovedAside;
}

void StateStore::save(const pb::CalibrationState& state) const {
  const std::string folder = folder_of(path_);
  make_dirs(folder);
  std::string text;
  if (!google::protobuf::TextFormat::PrintToString(state, &text)) throw std::runtime_error("cannot encode state");
  const std::string temporary = path_ + ".tmp";
  const int fd = open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write " + temporary + ": " + std::strerror(errno));
  const char* data = text.data();
  size_t left = text.size();
  while (left > 0) {
    const ssize_t n = write(fd, data, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      close(fd);
      throw std::runtime_error("cannot write " + temporary + ": " + std::strerror(errno));
    }
    data += n;
    left -= static_cast<size_t>(n);
  }
  fsync(fd);
  close(fd);
  if (std::rename(temporary.c_str(), path_.c_str()) != 0) {
    throw std::runtime_error("cannot replace " + path_ + ": " + std::strerror(errno));
  }
  const int dir = open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    fsync(dir);  // the rename itself is durable
    close(dir);
  }
}

}  // namespace proxfusion::calibration
