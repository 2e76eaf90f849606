#include "proxfusion/common/shm_cleanup.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <unordered_set>
#include <vector>

namespace proxfusion {
namespace {

std::vector<std::string> list(const std::string& dir) {
  std::vector<std::string> names;
  DIR* d = opendir(dir.c_str());
  if (!d) return names;  // no /dev/shm (not Linux): nothing to clean
  while (const dirent* entry = readdir(d)) names.emplace_back(entry->d_name);
  closedir(d);
  return names;
}

// True when the lock file's owner is gone: its exclusive lock can be taken. The lock is released
// again when the descriptor closes, after the files are removed.
bool owner_is_dead(const std::string& lock_path, int& fd) {
  fd = ::open(lock_path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;  // vanished or not ours: leave it
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return true;
  ::close(fd);
  fd = -1;
  return false;
}

size_t allocated_bytes(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 ? static_cast<size_t>(st.st_blocks) * 512u : 0u;
}

bool unlink_counting(const std::string& path, size_t& bytes) {
  const size_t size = allocated_bytes(path);
  if (::unlink(path.c_str()) != 0) return false;
  bytes += size;
  return true;
}

// The files directly in `dir` that a process this one can see has mapped (Linux: the path
// column of /proc/<pid>/maps). A process whose maps cannot be read (another user's, or gone
// meanwhile) is skipped: /dev/shm is sticky, so the files we may remove are our user's, mapped by
// our user's processes. Processes of another PID namespace (another container) are not seen.
std::unordered_set<std::string> files_mapped_in(const std::string& dir) {
  std::unordered_set<std::string> names;
  std::error_code error;
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(dir, error);
  const std::string prefix = (error ? std::filesystem::path(dir) : canonical).string() + "/";
  for (const std::string& entry : list("/proc")) {
    if (entry.empty() || entry.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream maps("/proc/" + entry + "/maps");
    for (std::string line; std::getline(maps, line);) {
      // address perms offset dev inode path; the path may end in " (deleted)".
      const size_t at = line.find(prefix);
      if (at == std::string::npos) continue;
      std::string name = line.substr(at + prefix.size());
      if (const size_t deleted = name.find(" (deleted)"); deleted != std::string::npos) name.resize(deleted);
      if (name.find('/') == std::string::npos) names.insert(name);
    }
  }
  return names;
}

}  // namespace

ShmCleanup clean_dead_fastdds_shm(bool ports, const std::string& dir) {
  ShmCleanup result;
  // Fast DDS 2.x names: segments "fastrtps_<16 hex>", ports "fastrtps_port<number>", each with a
  // lock file "_el" (exclusive) or "_sl" (shared), and a port mutex "sem.fastrtps_port<n>_mutex".
  static const std::regex segment_lock("^fastrtps_[0-9a-z]{16}_(el|sl)$");
  static const std::regex port_lock("^fastrtps_port[0-9]{1,5}_(el|sl)$");
  static const std::regex port_file("^fastrtps_port[0-9]{1,5}$");
  // Data-sharing pools ("fast_datasharing_<writer guid prefix>_<entity id>", ~9 MB for a plain
  // frame writer) and their readers' small segments have no lock file: a live owner cannot be
  // told from a dead one. Only with --ports (nothing runs) do they go; until then a writer killed
  // hard leaves its pool (camera_capture: 9.2 MB per kill), freed by the next `up` or launch.
  static const std::regex datasharing("^fast_datasharing_[0-9a-f.]+_[0-9a-f.]+$");
  const std::vector<std::string> names = list(dir);
  // With `ports`, a data-sharing segment or a port that a live process has mapped stays all the
  // same (counted in use): tests run in parallel, each cleaning up after its own system, and a
  // writer's pool removed under it is one no new reader can open ("Failed to open segment").
  const std::unordered_set<std::string> mapped = ports ? files_mapped_in(dir) : std::unordered_set<std::string>{};
  for (const std::string& name : names) {
    if (!ports || !std::regex_match(name, datasharing)) continue;
    if (mapped.count(name)) {
      result.segments_in_use += 1;
      continue;
    }
    size_t bytes = 0;
    if (!unlink_counting(dir + "/" + name, bytes)) continue;
    result.segments_removed += 1;
    result.bytes_freed += bytes;
  }
  for (const std::string& name : names) {
    // A port without a lock file was closed by its listener; senders may still have it open, so
    // while a system runs it must stay (common/src/dds_node.cpp never hands its number out
    // again); with --ports (nothing runs) it goes too.
    if (!ports || !std::regex_match(name, port_file)) continue;
    struct stat st {};
    const std::string base = dir + "/" + name;
    if (::stat((base + "_el").c_str(), &st) == 0 || ::stat((base + "_sl").c_str(), &st) == 0) continue;
    if (mapped.count(name)) {  // a sender still has it open
      result.ports_in_use += 1;
      continue;
    }
    size_t bytes = 0;
    if (!unlink_counting(base, bytes)) continue;
    unlink_counting(dir + "/sem." + name + "_mutex", bytes);
    result.ports_removed += 1;
    result.bytes_freed += bytes;
  }
  for (const std::string& name : names) {
    const bool is_segment = std::regex_match(name, segment_lock);
    const bool is_port = !is_segment && std::regex_match(name, port_lock);
    if (!is_segment && !is_port) continue;
    if (is_port && !ports) continue;
    const std::string lock_path = dir + "/" + name;
    const std::string base = name.substr(0, name.size() - 3);
    // A dead listener's port that a live sender still maps stays, with its lock file: the file is
    // what tells common/src/dds_node.cpp that the number was used, and a successor given the same
    // number would recreate the port while the sender goes on writing into the old one (a restarted
    // frame writer's reader heard nothing from it, in parallel tests that cleaned up, 2026-12-22).
    if (is_port && mapped.count(base)) {
      result.ports_in_use += 1;
      continue;
    }
    int fd = -1;
    if (!owner_is_dead(lock_path, fd)) {
      (is_segment ? result.segments_in_use : result.ports_in_use) += 1;
      continue;
    }
    size_t bytes = 0;
    unlink_counting(dir + "/" + base, bytes);
    if (is_port) unlink_counting(dir + "/sem." + base + "_mutex", bytes);
    unlink_counting(lock_path, bytes);
    ::close(fd);
    (is_segment ? result.segments_removed : result.ports_removed) += 1;
    result.bytes_freed += bytes;
  }
  return result;
}

}  // namespace proxfusion
