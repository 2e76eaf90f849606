#pragma once
// search_region's recogniser: perception's touch recognition over the model library the config
// names, wrapped as the behaviour's TouchRecogniser (exploration's core knows no perception type).
#include <string>

#include "proxfusion/exploration/region_search.h"

namespace proxfusion {
class Diagnostics;
namespace pb {
class ExplorationConfig;
}
}  // namespace proxfusion

namespace proxfusion::exploration {

/// Loads the model library (touch_models_file, relative to `config_dir`). When it cannot be
/// loaded the service still runs: the error is logged and counted (touch/library_unavailable),
/// and found objects stay "unknown". A cloud too small or a fit that explains nothing gives
/// "unknown" too (counted: touch/unrecognised). The support height is searched within 12 mm of
/// the one given (a learnt floor reads long by its reflectivity).
TouchRecogniser make_touch_recogniser(const pb::ExplorationConfig& config, const std::string& config_dir,
                                      Diagnostics& diagnostics);

}  // namespace proxfusion::exploration
