#include "proxfusion/common/shm_cleanup.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace proxfusion {
namespace {

namespace fs = std::filesystem;

struct ShmDir {
  fs::path path = fs::temp_directory_path() / ("proxfusion_shm_test_" + std::to_string(getpid()));
  ShmDir() { fs::create_directories(path); }
  ~ShmDir() { fs::remove_all(path); }
  void touch(const std::string& name, size_t bytes = 0) const { std::ofstream(path / name) << std::string(bytes, 'x'); }
  bool has(const std::string& name) const { return fs::exists(path / name); }
};

TEST(ShmCleanup, RemovesTheSegmentsWhoseOwnerIsGoneAndKeepsTheLockedOnes) {
  ShmDir dir;
  dir.touch("fastrtps_0123456789abcdef", 8192);  // dead owner: nobody holds its lock
  dir.touch("fastrtps_0123456789abcdef_el");
  dir.touch("fastrtps_fedcba9876543210", 4096);  // alive: this process holds its lock
  dir.touch("fastrtps_fedcba9876543210_el");
  const int held = ::open((dir.path / "fastrtps_fedcba9876543210_el").c_str(), O_RDONLY);
  ASSERT_GE(held, 0);
  ASSERT_EQ(::flock(held, LOCK_EX | LOCK_NB), 0);
  dir.touch("fastrtps_port7411");  // ports stay unless asked for
  dir.touch("fastrtps_port7411_el");
  dir.touch("sem.fastrtps_port7411_mutex");
  dir.touch("unrelated_file");

  // A second descriptor (as another process would see it) cannot take the held lock.
  const ShmCleanup segments_only = clean_dead_fastdds_shm(false, dir.path.string());
  EXPECT_EQ(segments_only.segments_removed, 1u);
  EXPECT_EQ(segments_only.segments_in_use, 1u);
  EXPECT_GE(segments_only.bytes_freed, 8192u);
  EXPECT_FALSE(dir.has("fastrtps_0123456789abcdef"));
  EXPECT_FALSE(dir.has("fastrtps_0123456789abcdef_el"));
  EXPECT_TRUE(dir.has("fastrtps_fedcba9876543210"));
  EXPECT_TRUE(dir.has("fastrtps_port7411"));

  const ShmCleanup with_ports = clean_dead_fastdds_shm(true, dir.path.string());
  EXPECT_EQ(with_ports.ports_removed, 1u);
  EXPECT_FALSE(dir.has("fastrtps_port7411"));
  EXPECT_FALSE(dir.has("fastrtps_port7411_el"));
  EXPECT_FALSE(dir.has("sem.fastrtps_port7411_mutex"));
  EXPECT_TRUE(dir.has("fastrtps_fedcba9876543210"));
  EXPECT_TRUE(dir.has("unrelated_file"));
  ::close(held);

  // Its owner gone, the last segment goes too.
  EXPECT_EQ(clean_dead_fastdds_shm(false, dir.path.string()).segments_removed, 1u);
  EXPECT_FALSE(dir.has("fastrtps_fedcba9876543210"));
}

TEST(ShmCleanup, AMissingDirectoryIsNothingToClean) {
  const ShmCleanup none = clean_dead_fastdds_shm(true, "/nonexistent/proxfusion");
  EXPECT_EQ(none.segments_removed + none.ports_removed + none.segments_in_use + none.ports_in_use, 0u);
}

TEST(ShmCleanup, PortsClosedCleanlyGoOnlyWithPorts) {
  ShmDir dir;
  dir.touch("fastrtps_port7413");  // closed by its listener: no lock file
  dir.touch("sem.fastrtps_port7413_mutex");
  EXPECT_EQ(clean_dead_fastdds_shm(false, dir.path.string()).ports_removed, 0u);
  EXPECT_TRUE(dir.has("fastrtps_port7413"));
  EXPECT_EQ(clean_dead_fastdds_shm(true, dir.path.string()).ports_removed, 1u);
  EXPECT_FALSE(dir.has("fastrtps_port7413"));
  EXPECT_FALSE(dir.has("sem.fastrtps_port7413_mutex"));
}

TEST(ShmCleanup, DataSharingSegmentsGoOnlyWithPorts) {
  // No lock file tells whether their writer lives: only when nothing runs.
  ShmDir dir;
  const std::string pool = "fast_datasharing_01.0f.78.fd.06.42.e0.17.00.00.00.00_0.0.1.3";
  const std::string reader = "fast_datasharing_01.0f.78.fd.07.42.3d.45.01.00.00.00_0.0.1.4";
  dir.touch(pool, 4096);
  dir.touch(reader, 512);
  EXPECT_EQ(clean_dead_fastdds_shm(false, dir.path.string()).segments_removed, 0u);
  EXPECT_TRUE(dir.has(pool));
  const ShmCleanup with_ports = clean_dead_fastdds_shm(true, dir.path.string());
  EXPECT_EQ(with_ports.segments_removed, 2u);
  EXPECT_GE(with_ports.bytes_freed, 4096u);
  EXPECT_FALSE(dir.has(pool));
  EXPECT_FALSE(dir.has(reader));
}

// A file this process maps, for as long as the object lives.
class Mapping {
 public:
  explicit Mapping(const fs::path& path) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
    if (fd >= 0) {
      address_ = ::mmap(nullptr, 4096, PROT_READ, MAP_SHARED, fd, 0);
      ::close(fd);  // the mapping stays
    }
  }
  ~Mapping() {
    if (ok()) ::munmap(address_, 4096);
  }
  Mapping(const Mapping&) = delete;
  Mapping& operator=(const Mapping&) = delete;
  bool ok() const { return address_ != nullptr && address_ != MAP_FAILED; }

 private:
  void* address_ = nullptr;
};

// Even with `ports`, what a live process maps stays: tests run in parallel and each cleans up
// after its own system; a writer's pool removed under it could not be opened by a new reader
// (frame_sharing_restart_test failed so in CI, 2026-12-22, while another test cleaned up).
TEST(ShmCleanup, WithPortsADataSharingSegmentOrPortThatALiveProcessMapsStays) {
  ShmDir dir;
  const std::string pool = "fast_datasharing_01.0f.78.fd.06.42.e0.17.00.00.00.00_0.0.1.3";
  const std::string port = "fastrtps_port7415";       // closed by its listener, still open at a sender
  const std::string dead_port = "fastrtps_port7417";  // its listener killed (a lock nobody holds)
  dir.touch(pool, 4096);
  dir.touch(port, 4096);
  dir.touch(dead_port, 4096);
  dir.touch(dead_port + "_el");
  {
    const Mapping pool_mapped(dir.path / pool);
    const Mapping port_mapped(dir.path / port);
    const Mapping dead_port_mapped(dir.path / dead_port);
    ASSERT_TRUE(pool_mapped.ok() && port_mapped.ok() && dead_port_mapped.ok());
    const ShmCleanup result = clean_dead_fastdds_shm(true, dir.path.string());
    EXPECT_EQ(result.segments_removed, 0u);
    EXPECT_EQ(result.segments_in_use, 1u);
    EXPECT_EQ(result.ports_removed, 0u);
    EXPECT_EQ(result.ports_in_use, 2u);
    EXPECT_TRUE(dir.has(pool));
    EXPECT_TRUE(dir.has(port));
    EXPECT_TRUE(dir.has(dead_port));
    EXPECT_TRUE(dir.has(dead_port + "_el"));
  }
  const ShmCleanup unmapped = clean_dead_fastdds_shm(true, dir.path.string());
  EXPECT_EQ(unmapped.segments_removed, 1u);
  EXPECT_EQ(unmapped.ports_removed, 2u);
  EXPECT_FALSE(dir.has(pool));
  EXPECT_FALSE(dir.has(port));
  EXPECT_FALSE(dir.has(dead_port));
}

}  // namespace
}  // namespace proxfusion
