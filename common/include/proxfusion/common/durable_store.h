#pragma once
// Files that must survive a crash at any instant: the calibration's pairs, an experiment's
// progress. A store holds one Protobuf message as text format in one file and replaces it
// atomically (write a temporary file, fsync it, rename it over the old one, fsync the folder), so
// after a crash the file holds either the old or the new message, never a torn one.
//
//   DurableStore store(state_dir + "/calibration.state.textproto");
//   std::string why;
//   switch (store.load(&state, &why)) { ... }   // kLoaded, kMissing, kCorruptMovedAside
//   store.save(state);                          // throws std::runtime_error, old file kept
//
// A file that does not parse is moved aside to "<path>.corrupt-<unix time>" (never deleted: a
// person may want it) and load() reports it, so the owner starts empty, counts and logs it.
#include <string>

namespace google::protobuf {
class Message;
}

namespace proxfusion {

class DurableStore {
 public:
  explicit DurableStore(std::string path) : path_(std::move(path)) {}

  enum class LoadStatus { kLoaded, kMissing, kCorruptMovedAside };
  /// Reads the message (cleared first). `why` (may be null) says what was wrong with a corrupt
  /// file and where it went.
  LoadStatus load(google::protobuf::Message* message, std::string* why) const;
  /// Replaces the file with `message`; creates missing folders. Throws std::runtime_error naming
  /// the file and the system's reason when it cannot (the previous file stays as it was).
  void save(const google::protobuf::Message& message) const;
  /// The same for a text the owner formatted itself (e.g. a message under comment lines that
  /// load() would skip). Throws like save().
  void save_text(const std::string& text) const;
  /// Deletes the file (no error when it is already gone). Throws when it exists and stays.
  void remove() const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace proxfusion
