#include "proxfusion/coordinator/cube_selection.h"

#include <gtest/gtest.h>

namespace proxfusion::coordinator {
namespace {

// Cubes on a table (z = 0.0125 m): a row along y and one cube off it.
std::vector<Vector3> row_and_one_off() {
  return {Vector3(0.60, -0.20, 0.0125), Vector3(0.61, 0.00, 0.0125), Vector3(0.60, 0.20, 0.0125),
          Vector3(0.45, 0.05, 0.0125), Vector3(0.605, 0.10, 0.0125)};
}

TEST(CubeSelection, TheFirstCubeIsTheFirstOfTheRandomOrder) {
  const auto cubes = row_and_one_off();
  EXPECT_EQ(next_cube_to_verify(cubes, {}, {}, {2, 0, 1, 3, 4}, VerifyOrder::kSpread), 2u);
  EXPECT_EQ(next_cube_to_verify(cubes, {}, {true, false, true, false, false}, {2, 0, 1, 3, 4}, VerifyOrder::kSpread),
            1u);
}

TEST(CubeSelection, SpreadTakesTheFarthestCubeAndThenTheOneOffTheirLine) {
  const auto cubes = row_and_one_off();
  const std::vector<size_t> random = {0, 1, 4, 2, 3};
  const auto second = next_cube_to_verify(cubes, {true, false, false, false, false}, {}, random, VerifyOrder::kSpread);
  ASSERT_TRUE(second);
  EXPECT_EQ(*second, 2u);  // 0.40 m away, the farthest from cube 0
  const auto third = next_cube_to_verify(cubes, {true, false, true, false, false}, {}, random, VerifyOrder::kSpread);
  ASSERT_TRUE(third);
  EXPECT_EQ(*third, 3u);  // 15 cm off the row; cubes 1 and 4 are within 1 cm of it
  // The random order would have taken the nearly collinear cube 1.
  EXPECT_EQ(next_cube_to_verify(cubes, {true, false, true, false, false}, {}, random, VerifyOrder::kRandom), 1u);
}

TEST(CubeSelection, UnavailableCubesAreSkippedAndNothingIsLeftAtTheEnd) {
  const auto cubes = row_and_one_off();
  const std::vector<size_t> random = {0, 1, 2, 3, 4};
  std::vector<bool> failed(cubes.size(), false);
  failed[3] = true;  // its search failed: the next best is the cube off the row the most
  const auto third =
      next_cube_to_verify(cubes, {true, false, true, false, false}, failed, random, VerifyOrder::kSpread);
  ASSERT_TRUE(third);
  EXPECT_TRUE(*third == 1u || *third == 4u);
  EXPECT_FALSE(next_cube_to_verify(cubes, {true, true, true, false, true}, failed, random, VerifyOrder::kSpread));
  EXPECT_FALSE(next_cube_to_verify({}, {}, {}, {}, VerifyOrder::kSpread));
}

TEST(CubeSelection, SpreadIsTheWidthAndLengthOfTheSet) {
  EXPECT_DOUBLE_EQ(spread_of({Vector3(0, 0, 0)}).length, 0.0);
  const Spread line = spread_of({Vector3(0, 0, 0), Vector3(0.2, 0, 0), Vector3(0.4, 0, 0)});
  EXPECT_NEAR(line.width, 0.0, 1e-12);
  EXPECT_NEAR(line.length, std::sqrt(0.08), 1e-12);  // sqrt(0.2^2 + 0^2 + 0.2^2)
  const Spread triangle = spread_of({Vector3(0, 0, 0), Vector3(0.2, 0, 0), Vector3(0.1, 0.1, 0)});
  EXPECT_GT(triangle.width, 0.05);
}

}  // namespace
}  // namespace proxfusion::coordinator
