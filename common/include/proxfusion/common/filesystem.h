#pragma once
// The few file-system operations the services and tools need, with errors that name the path.
#include <string>

namespace proxfusion {

/// Creates `path` and every missing parent (mode 0755). Throws std::runtime_error naming the
/// first folder that cannot be made; an existing folder is fine.
void make_dirs(const std::string& path);

/// The folder part of `path` ("." when it has none).
std::string folder_of(const std::string& path);

/// The environment variable `name`, or `fallback` when it is unset or empty.
std::string env_or(const char* name, const std::string& fallback);

/// The shared data folder (meshes, photos, clouds): $PROXFUSION_SHARED_DATA, else the build's.
std::string shared_data_dir();
/// `path` with a leading "${PROXFUSION_SHARED_DATA}" replaced by shared_data_dir().
std::string expand_shared_data(const std::string& path);

}  // namespace proxfusion
