#pragma once
// The calibration's persisted state: written atomically (a temporary file, fsync, rename, fsync
// of the folder), so a crash at any moment leaves either the old or the new state on disk, never
// a torn one. A file that does not parse is moved aside (".corrupt-<time>") and the service starts
// empty rather than refusing to run; the caller is told so it can count and log it.
#include <optional>
#include <string>

#include "calibration.pb.h"

namespace proxfusion::calibration {

class StateStore {
 public:
  explicit StateStore(std::string path) : path_(std::move(path)) {}

  enum class LoadStatus { kLoaded, kMissing, kCorruptMovedAside };
  /// Reads the state; `why` says what was wrong with a corrupt file.
  LoadStatus load(pb::CalibrationState* state, std::string* why) const;
  /// Replaces the state on disk. Throws std::runtime_error when it cannot be written (the
  /// previous state stays).
  void save(const pb::CalibrationState& state) const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace proxfusion::calibration
