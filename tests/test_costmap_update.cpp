// Costmap::update over a changed box gives exactly the costs and distances of a full build.
#include <catch2/catch.hpp>

#include "algos/planning/costmap.hpp"
#include "hal/support/random.hpp"

using namespace sae;
using namespace sae::algos;

TEST_CASE("incremental costmap update equals a full rebuild after random changes") {
  OccupancyOptions o;
  o.resolution_m = 0.05;
  o.width_m = 6.0;
  o.height_m = 4.0;
  OccupancyGrid grid;
  REQUIRE(grid.reserve(o));
  CostmapOptions co;
  Costmap incremental, full;
  REQUIRE(incremental.reserve(co, grid));
  REQUIRE(full.reserve(co, grid));
  Random random(5);
  REQUIRE(incremental.update(grid, CellBox{}) == Costmap::BuildResult::built);  // first call builds
  for (int round = 0; round < 60; ++round) {
    // Reveal or change a random rectangle: free, occupied or back to unknown cells.
    const int x0 = static_cast<int>(random.below(static_cast<std::uint64_t>(grid.width())));
    const int y0 = static_cast<int>(random.below(static_cast<std::uint64_t>(grid.height())));
    const int x1 = std::min(grid.width() - 1, x0 + static_cast<int>(random.below(25)));
    const int y1 = std::min(grid.height() - 1, y0 + static_cast<int>(random.below(25)));
    CellBox changed;
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double u = random.uniform();
        grid.set_log_odds({x, y}, u < 0.6 ? -1.0f : (u < 0.8 ? 1.0f : 0.0f));
        changed.include(CellIndex{x, y});
      }
    REQUIRE(incremental.update(grid, changed) == Costmap::BuildResult::built);
    REQUIRE(full.build(grid) == Costmap::BuildResult::built);
    REQUIRE(incremental.costs() == full.costs());
    for (int y = 0; y < grid.height(); y += 7)
      for (int x = 0; x < grid.width(); x += 7)
        REQUIRE(incremental.obstacle_distance_m({x, y}) == full.obstacle_distance_m({x, y}));
  }
}

TEST_CASE("a costmap update in slices of rows gives the costs of one update, for any slice size") {
  OccupancyOptions o;
  o.resolution_m = 0.05;
  o.width_m = 5.0;
  o.height_m = 3.0;
  OccupancyGrid grid;
  REQUIRE(grid.reserve(o));
  CostmapOptions co;
  Costmap sliced, whole;
  REQUIRE(sliced.reserve(co, grid));
  REQUIRE(whole.reserve(co, grid));
  Random random(11);
  for (int round = 0; round < 30; ++round) {
    const int x0 = static_cast<int>(random.below(static_cast<std::uint64_t>(grid.width())));
    const int y0 = static_cast<int>(random.below(static_cast<std::uint64_t>(grid.height())));
    CellBox changed;
    for (int y = y0; y <= std::min(grid.height() - 1, y0 + 20); ++y)
      for (int x = x0; x <= std::min(grid.width() - 1, x0 + 30); ++x) {
        const double u = random.uniform();
        grid.set_log_odds({x, y}, u < 0.6 ? -1.0f : (u < 0.8 ? 1.0f : 0.0f));
        changed.include(CellIndex{x, y});
      }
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
