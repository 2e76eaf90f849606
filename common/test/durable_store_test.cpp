#include "proxfusion/common/durable_store.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "calibration.pb.h"

namespace proxfusion {
namespace {

std::string fresh_dir(const std::string& name) {
  const std::string dir = std::string(::testing::TempDir()) + "/durable_" + name + "_" + std::to_string(getpid());
  std::system(("rm -rf " + dir).c_str());
  return dir;
}

TEST(DurableStore, SavedStateLoadsBack) {
  DurableStore store(fresh_dir("roundtrip") + "/sub/calibration.state.textproto");
  pb::CalibrationState state;
  state.set_revision(7);
  auto* pair = state.add_pair();
  pair->set_object_id("cube_1");
  pair->mutable_touch_centroid_base()->set_x(0.5);
  store.save(state);
  pb::CalibrationState back;
  ASSERT_EQ(store.load(&back, nullptr), DurableStore::LoadStatus::kLoaded);
  EXPECT_EQ(back.revision(), 7u);
  ASSERT_EQ(back.pair_size(), 1);
  EXPECT_DOUBLE_EQ(back.pair(0).touch_centroid_base().x(), 0.5);
  EXPECT_FALSE(std::ifstream(store.path() + ".tmp").good()) << "the temporary file is renamed away";
}

TEST(DurableStore, MissingFileIsNotAnError) {
  DurableStore store(fresh_dir("missing") + "/calibration.state.textproto");
  pb::CalibrationState state;
  EXPECT_EQ(store.load(&state, nullptr), DurableStore::LoadStatus::kMissing);
}

TEST(DurableStore, CorruptFileIsMovedAsideNotLost) {
  const std::string dir = fresh_dir("corrupt");
  DurableStore store(dir + "/calibration.state.textproto");
  store.save(pb::CalibrationState());
  std::ofstream(store.path()) << "pair { object_id: \"cube\" touch_centroid_base { x: oops } }";
  pb::CalibrationState state;
  std::string why;
  EXPECT_EQ(store.load(&state, &why), DurableStore::LoadStatus::kCorruptMovedAside);
  EXPECT_NE(why.find(".corrupt-"), std::string::npos);
  const std::string aside = why.substr(why.rfind("moved to ") + 9);
  EXPECT_TRUE(std::ifstream(aside).good()) << aside;
  EXPECT_EQ(store.load(&state, nullptr), DurableStore::LoadStatus::kMissing);
}

}  // namespace
}  // namespace proxfusion

namespace proxfusion {
namespace {

TEST(DurableStore, SaveIntoAPathThatIsAFileFailsNamingIt) {
  const std::string dir = std::string(::testing::TempDir()) + "/durable_blocked_" + std::to_string(getpid());
  std::system(("rm -rf " + dir + " && mkdir -p " + dir + " && touch " + dir + "/file").c_str());
  DurableStore store(dir + "/file/state.textproto");
  try {
    store.save(pb::CalibrationState());
    FAIL() << "saving under a regular file must throw";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(dir + "/file"), std::string::npos) << error.what();
  }
}

TEST(DurableStore, RemoveDeletesAndToleratesAMissingFile) {
  const std::string dir = std::string(::testing::TempDir()) + "/durable_remove_" + std::to_string(getpid());
  DurableStore store(dir + "/state.textproto");
  store.save(pb::CalibrationState());
  store.remove();
  pb::CalibrationState state;
  EXPECT_EQ(store.load(&state, nullptr), DurableStore::LoadStatus::kMissing);
  EXPECT_NO_THROW(store.remove());
}

}  // namespace
}  // namespace proxfusion
