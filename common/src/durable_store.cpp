#include "proxfusion/common/durable_store.h"

#include <fcntl.h>
#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "proxfusion/common/filesystem.h"

namespace proxfusion {

namespace {

[[noreturn]] void fail(const std::string& what, const std::string& path) {
  throw std::runtime_error("cannot " + what + " " + path + ": " + std::strerror(errno));
}

}  // namespace

DurableStore::LoadStatus DurableStore::load(google::protobuf::Message* message, std::string* why) const {
  message->Clear();
  std::ifstream in(path_);
  if (!in) return LoadStatus::kMissing;
  std::ostringstream text;
  text << in.rdbuf();
  if (google::protobuf::TextFormat::ParseFromString(text.str(), message)) return LoadStatus::kLoaded;
  message->Clear();
  const std::string aside = path_ + ".corrupt-" + std::to_string(std::time(nullptr));
  const bool moved = std::rename(path_.c_str(), aside.c_str()) == 0;
  if (why) {
    *why = path_ + " does not parse as " + message->GetTypeName() + "; " +
           (moved ? "moved to " + aside : "could not move it aside: " + std::string(std::strerror(errno)));
  }
  return LoadStatus::kCorruptMovedAside;
}

void DurableStore::save(const google::protobuf::Message& message) const {
  std::string text;
  if (!google::protobuf::TextFormat::PrintToString(message, &text)) {
    throw std::runtime_error("cannot encode " + message.GetTypeName() + " for " + path_);
  }
  save_text(text);
}

void DurableStore::save_text(const std::string& text) const {
  const std::string folder = folder_of(path_);
  make_dirs(folder);
  const std::string temporary = path_ + ".tmp";
  const int fd = open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("write", temporary);
  const char* data = text.data();
  size_t left = text.size();
  while (left > 0) {
    const ssize_t n = write(fd, data, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int saved = errno;
      close(fd);
      errno = saved;
      fail("write", temporary);
    }
    data += n;
    left -= static_cast<size_t>(n);
  }
  // The data must be on disk before the rename makes it the current file.
  if (fsync(fd) != 0) {
    const int saved = errno;
    close(fd);
    errno = saved;
    fail("flush", temporary);
  }
  if (close(fd) != 0) fail("close", temporary);
  if (std::rename(temporary.c_str(), path_.c_str()) != 0) fail("replace", path_);
  // The rename itself is durable only once the folder is flushed.
  const int dir = open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir < 0) fail("open folder", folder);
  const int synced = fsync(dir);
  close(dir);
  if (synced != 0) fail("flush folder", folder);
}

void DurableStore::remove() const {
  if (std::remove(path_.c_str()) != 0 && errno != ENOENT) fail("remove", path_);
}

}  // namespace proxfusion
