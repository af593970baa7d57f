// The lane occupancy a frame reports (laneOccupancy, VulkanStats::laneOccupancy).
#include "loader/scene_loader.h"
#include "vulkan/vulkan_renderer.h"
#include "vulkan_test_util.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <utility>
#include <vector>

namespace bendray {
namespace {

using test::scenePath;
using test::validated;

// Lane occupancy by hand: two 8x8 workgroups of a 16x8 frame (or 12x8, whose second
// workgroup has four idle columns), subgroups of 32 lanes (four rows of eight).
TEST(LaneOccupancy, CountsTheLongestRayOfEverySubgroup) {
  Film film(16, 8);
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 16; ++i) film.at(Aov::Steps, i, j) = 10;
  const std::vector<std::pair<int, int>> oneBand{{0, 8}};
  EXPECT_DOUBLE_EQ(laneOccupancy(film, oneBand, 32), 1.0);
  film.at(Aov::Steps, 3, 2) = 40;  // subgroup 0 of workgroup 0: 31 x 10 + 40 over 32 x 40
  EXPECT_NEAR(laneOccupancy(film, oneBand, 32), (350.0 + 3 * 320) / (1280.0 + 3 * 320), 1e-12);
  // Subgroups of 8 lanes (one row each): only row 2 of workgroup 0 waits for the long ray.
  EXPECT_NEAR(laneOccupancy(film, oneBand, 8), (110.0 + 15 * 80) / (320.0 + 15 * 80), 1e-12);
  // Bands of 2 and 6 rows: subgroups that hold rows past their band's end run with
  // those lanes idle (16 of 32 in four of the six busy subgroups).
  const std::vector<std::pair<int, int>> twoBands{{0, 2}, {2, 6}};
  EXPECT_NEAR(laneOccupancy(film, twoBands, 32), (4 * 160.0 + 350 + 320) / (4 * 320.0 + 1280 + 320),
              1e-12);
  Film narrow(12, 8);
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 12; ++i) narrow.at(Aov::Steps, i, j) = 10;
  EXPECT_NEAR(laneOccupancy(narrow, oneBand, 32), 960.0 / 1280.0, 1e-12);
  EXPECT_DOUBLE_EQ(laneOccupancy(Film(16, 8), oneBand, 32), 1.0);
}

TEST(LaneOccupancy, RenderReportsTheOccupancyOfItsFilm) {
  REQUIRE_DEVICE();
  const Scene scene =
      loadScene(scenePath("kerr_disk.toml"), {"render.width=40", "render.height=24"});
  VulkanRenderer gpu(scene, validated());
  VulkanStats stats;
  const Film film = gpu.render(&stats);
  EXPECT_GT(stats.subgroupSize, 0);
  EXPECT_GT(stats.laneOccupancy, 0.2);
  EXPECT_LT(stats.laneOccupancy, 1.0);  // the disk's edge and the shadow mix short and long rays
  EXPECT_NEAR(stats.laneOccupancy, laneOccupancy(film, {{0, 24}}, stats.subgroupSize), 1e-12);
  EXPECT_EQ(film.metadata.at("bendray:lane_occupancy"), fmt::format("{:.4f}", stats.laneOccupancy));
}

}  // namespace
}  // namespace bendray
