#pragma once
// An experiment's progress in its durable store, read back by a restarted coordinator: the
// loading and saving every experiment does the same way.
#include <functional>
#include <string>

#include "proxfusion/common/durable_store.h"

namespace google::protobuf {
class Message;
}

namespace proxfusion::coordinator {

/// Loads `state` from `store`. A state `is_current` rejects (another experiment's or another
/// configuration's) is cleared, and so is a corrupt file (the store moved it aside); each case
/// is logged, naming `what` ("the handle search", ...). True when it resumes.
bool load_progress(const DurableStore& store, google::protobuf::Message* state, const std::function<bool()>& is_current,
                   const std::string& what);

/// Saves `state`. A failure is logged and the experiment goes on: only a restart would lose the
/// progress made since the last save.
void save_progress(const DurableStore& store, const google::protobuf::Message& state, const std::string& what);

}  // namespace proxfusion::coordinator
