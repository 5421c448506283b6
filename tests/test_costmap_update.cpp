// Costmap::update over a changed box gives exactly the costs and distances of a full build.
#include <catch2/catch.hpp>

#include "algos/planning/costmap.hpp"
#include "hal/support/random.hpp"
#include "tests/test_planning_grids.hpp"

using namespace sae;
using namespace sae::algos;

namespace {

// Reserves each costmap for `grid` with the default options.
void reserve_for(const OccupancyGrid& grid, Costmap& a, Costmap& b) {
  REQUIRE(a.reserve(CostmapOptions{}, grid));
  REQUIRE(b.reserve(CostmapOptions{}, grid));
}

// Makes every cell of [x0, x1] x [y0, y1] free (60 %), occupied (20 %) or unknown again (20 %),
// drawn from `random` row by row; returns the box.
CellBox repaint(OccupancyGrid& grid, Random& random, int x0, int y0, int x1, int y1) {
  CellBox changed;
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const double u = random.uniform();
      grid.set_log_odds({x, y}, u < 0.6 ? -1.0f : (u < 0.8 ? 1.0f : 0.0f));
      changed.include(CellIndex{x, y});
    }
  return changed;
}

}  // namespace

TEST_CASE("incremental costmap update equals a full rebuild after random changes") {
  OccupancyGrid grid = test::centred_grid(0.05, 6.0, 4.0);
  Costmap incremental, full;
  reserve_for(grid, incremental, full);
  Random random(5);
  REQUIRE(incremental.update(grid, CellBox{}) == Costmap::BuildResult::built);  // first call builds
  for (int round = 0; round < 60; ++round) {
    // Reveal or change a random rectangle: free, occupied or back to unknown cells.
    const int x0 = static_cast<int>(random.below(static_cast<std::uint64_t>(grid.width())));
    const int y0 = static_cast<int>(random.below(static_cast<std::uint64_t>(grid.height())));
    const int x1 = std::min(grid.width() - 1, x0 + static_cast<int>(random.below(25)));
    const int y1 = std::min(grid.height() - 1, y0 + static_cast<int>(random.below(25)));
    const CellBox changed = repaint(grid, random, x0, y0, x1, y1);
    REQUIRE(incremental.update(grid, changed) == Costmap::BuildResult::built);
    REQUIRE(full.build(grid) == Costmap::BuildResult::built);
    REQUIRE(incremental.costs() == full.costs());
    for (int y = 0; y < grid.height(); y += 7)
      for (int x = 0; x < grid.width(); x += 7)
        REQUIRE(incremental.obstacle_distance_m({x, y}) == full.obstacle_distance_m({x, y}));
  }
}

TEST_CASE("a costmap update in slices of rows gives the costs of one update, for any slice size") {
  OccupancyGrid grid = test::centred_grid(0.05, 5.0, 3.0);
  Costmap sliced, whole;
  reserve_for(grid, sliced, whole);
  Random random(11);
  for (int round = 0; round < 30; ++round) {
    const int x0 = static_cast<int>(random.below(static_cast<std::uint64_t>(grid.width())));
    const int y0 = static_cast<int>(random.below(static_cast<std::uint64_t>(grid.height())));
    const CellBox changed = repaint(grid, random, x0, y0, std::min(grid.width() - 1, x0 + 30),
                                    std::min(grid.height() - 1, y0 + 20));
    // The first round builds everything: a staged update before any build covers the grid.
    REQUIRE(sliced.begin_update(grid, changed) == Costmap::BuildResult::built);
    const std::size_t slice = 1 + random.below(2000);  // from one row per call to many
    std::uint64_t work = 0;
    int calls = 1;
    while (!sliced.step_update(grid, slice, work)) ++calls;
    CHECK(sliced.built());
    REQUIRE(whole.build(grid) == Costmap::BuildResult::built);
    REQUIRE(sliced.costs() == whole.costs());
    // Each call does whole rows up to the slice: the work of one is bounded by slice + a row.
    CHECK(work <= static_cast<std::uint64_t>(calls) *
                      (slice + 2 * static_cast<std::uint64_t>(grid.width())));
  }
}
