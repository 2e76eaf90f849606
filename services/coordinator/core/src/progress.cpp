#include "progress.h"

#include <google/protobuf/message.h>

#include <exception>

#include "proxfusion/common/log.h"

namespace proxfusion::coordinator {

bool load_progress(const DurableStore& store, google::protobuf::Message* state, const std::function<bool()>& is_current,
                   const std::string& what) {
  std::string why;
  switch (store.load(state, &why)) {
    case DurableStore::LoadStatus::kLoaded:
      if (!is_current()) {
        PF_LOG(Info) << store.path() << " holds another configuration's " << what << ": starting over";
        state->Clear();
        return false;
      }
      PF_LOG(Info) << "resuming " << what << " from " << store.path();
      return true;
    case DurableStore::LoadStatus::kCorruptMovedAside:
      PF_LOG(Error) << why << "; starting " << what << " over";
      state->Clear();
      return false;
    case DurableStore::LoadStatus::kMissing:
      break;
  }
  return false;
}

void save_progress(const DurableStore& store, const google::protobuf::Message& state, const std::string& what) {
  try {
    store.save(state);
  } catch (const std::exception& error) {
    PF_LOG(Error) << "cannot save the progress of " << what << ": " << error.what();
  }
}

}  // namespace proxfusion::coordinator
