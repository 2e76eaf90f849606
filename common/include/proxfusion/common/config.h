#pragma once
// Configuration files: Protobuf messages in text format, validated at load.
//
// Every error names the file, the line and the field, e.g.
//   deploy/config/perception.textproto:12:3: field 'segmentation.cluster_tolerance': must be > 0 (is -0.01)
// Schema-level rules live in the .proto files as the (proxfusion.pb.rules) field option (min, max,
// required, non-empty); service-specific checks call ConfigFile::fail(), which finds the line of
// the field from the parse.
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace google::protobuf {
class Message;
}

namespace proxfusion {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ConfigFile {
 public:
  /// Parses `path` into `message` (which keeps its schema defaults for absent fields) and checks the
  /// schema rules. Throws ConfigError naming file, line and field on the first problem.
  static ConfigFile load(const std::string& path, google::protobuf::Message* message);
  /// Same, then merges each override file over it in order: a scalar given again replaces the
  /// value, a sub-message merges, a repeated field appends. Rules are checked on the result.
  static ConfigFile load(const std::string& path, google::protobuf::Message* message,
                         const std::vector<std::string>& override_paths);
  /// Same for text held in memory; `name` is used in messages in place of a file name.
  static ConfigFile parse(const std::string& text, const std::string& name, google::protobuf::Message* message);

  ConfigFile(ConfigFile&&) noexcept;
  ConfigFile& operator=(ConfigFile&&) noexcept;
  ~ConfigFile();

  /// "file:line:column" of a field path such as "camera.fx" or "objects[2].size", or of the
  /// closest enclosing field that appears in the file, or "file" when none does.
  std::string location(const std::string& field_path) const;
  /// Throws ConfigError("<location>: field '<field_path>': <reason>").
  [[noreturn]] void fail(const std::string& field_path, const std::string& reason) const;
  const std::string& name() const;

 private:
  struct Impl;
  explicit ConfigFile(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Directory part of a path ("" for a bare file name); used to resolve paths given in a config
/// relative to the config file itself.
std::string directory_of(const std::string& path);
/// `path` if absolute, else `base_dir/path`.
std::string resolve_path(const std::string& base_dir, const std::string& path);

}  // namespace proxfusion
