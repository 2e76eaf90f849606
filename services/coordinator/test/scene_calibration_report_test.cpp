#include "proxfusion/coordinator/scene_calibration_report.h"

#include <gtest/gtest.h>

namespace proxfusion::coordinator {
namespace {

TEST(SceneCalibrationReport, MatchesNearestPairsFirstAndMeasuresOffsets) {
  const std::vector<TruthCube> truth = {{"a", {0.5, 0.0, 0.0125}}, {"b", {0.6, 0.1, 0.0125}}};
  std::vector<VisionCube> vision(3);
  vision[0].p_camera = {0.52, 0.0, 0.0125};  // 2 cm from a
  vision[1].p_camera = {0.6, 0.13, 0.0125};  // 3 cm from b
  vision[2].p_camera = {0.9, -0.3, 0.0125};  // nothing near
  match_to_truth(vision, truth, Isometry3::Identity(), 0.08);
  EXPECT_EQ(vision[0].truth_index, 0);
  EXPECT_EQ(vision[1].truth_index, 1);
  EXPECT_EQ(vision[2].truth_index, -1);
  const Offsets o = offsets(vision, truth, Isometry3::Identity());
  EXPECT_EQ(o.count, 2u);
  EXPECT_NEAR(o.mean, 0.025, 1e-12);
  EXPECT_NEAR(o.max, 0.03, 1e-12);
  // Through an extrinsic that removes the error, the offsets vanish.
  Isometry3 shift = Isometry3::Identity();
  shift.translation() = Vector3(-0.02, 0, 0);
  EXPECT_NEAR(offsets({vision[0]}, truth, shift).mean, 0.0, 1e-12);
}

TEST(SceneCalibrationReport, RowsAreMeanAndSampleSdOverSeeds) {
  std::vector<pb::SeedRun> runs(3);
  const double values[3][2] = {{3.0, 1.0}, {4.0, 2.0}, {5.0, 3.0}};
  for (int s = 0; s < 3; ++s) {
    for (int k = 0; k < 2; ++k) {
      auto* row = runs[s].add_rows();
      row->set_cubes_verified(k);
      row->set_update(paper_update(k));
      row->set_mean_offset_cm(values[s][k]);
    }
  }
  const auto rows = aggregate_rows(runs);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_NEAR(rows[0].mean_offset_cm(), 4.0, 1e-12);
  EXPECT_NEAR(rows[0].sd_offset_cm(), 1.0, 1e-12);
  EXPECT_EQ(rows[1].update(), "translation");
  EXPECT_NEAR(rows[1].paper_offset_cm(), 1.48, 1e-12);
  pb::SceneCalibrationReport report;
  for (const auto& r : rows) *report.add_rows() = r;
  EXPECT_NE(format_table(report).find("3.39"), std::string::npos);
}

}  // namespace
}  // namespace proxfusion::coordinator
