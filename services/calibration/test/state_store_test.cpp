#include "proxfusion/calibration/state_store.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

namespace proxfusion::calibration {
namespace {

std::string fresh_dir(const std::string& name) {
  const std::string dir = std::string(::testing::TempDir()) + "/state_" + name + "_" + std::to_string(getpid());
  std::system(("rm -rf " + dir).c_str());
  return dir;
}

TEST(StateStore, SavedStateLoadsBack) {
  StateStore store(fresh_dir("roundtrip") + "/sub/calibration.state.textproto");
  pb::CalibrationState state;
  state.set_revision(7);
  auto* pair = state.add_pair();
  pair->set_object_id("cube_1");
  pair->mutable_touch_centroid_base()->set_x(0.5);
  store.save(state);
  pb::CalibrationState back;
  ASSERT_EQ(store.load(&back, nullptr), StateStore::LoadStatus::kLoaded);
  EXPECT_EQ(back.revision(), 7u);
  ASSERT_EQ(back.pair_size(), 1);
  EXPECT_DOUBLE_EQ(back.pair(0).touch_centroid_base().x(), 0.5);
  EXPECT_FALSE(std::ifstream(store.path() + ".tmp").good()) << "the temporary file is renamed away";
}

TEST(StateStore, MissingFileIsNotAnError) {
  StateStore store(fresh_dir("missing") + "/calibration.state.textproto");
  pb::CalibrationState state;
  EXPECT_EQ(store.load(&state, nullptr), StateStore::LoadStatus::kMissing);
}

TEST(StateStore, CorruptFileIsMovedAsideNotLost) {
  const std::string dir = fresh_dir("corrupt");
  StateStore store(dir + "/calibration.state.textproto");
  store.save(pb::CalibrationState());
  std::ofstream(store.path()) << "pair { object_id: \"cube\" touch_centroid_base { x: oops } }";
  pb::CalibrationState state;
  std::string why;
  EXPECT_EQ(store.load(&state, &why), StateStore::LoadStatus::kCorruptMovedAside);
  EXPECT_NE(why.find(".corrupt-"), std::string::npos);
  const std::string aside = why.substr(why.rfind("moved to ") + 9);
  EXPECT_TRUE(std::ifstream(aside).good()) << aside;
  EXPECT_EQ(store.load(&state, nullptr), StateStore::LoadStatus::kMissing);
}

}  // namespace
}  // namespace proxfusion::calibration
