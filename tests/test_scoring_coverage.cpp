// Coverage scoring against ground truth (tools/common/scoring): the map grid is anchored at the
// start pose, not at the truth raster, so a free truth cell beside a wall can fall into a map cell
// that straddles the wall. Hand-worked case: a 1 m x 1 m room at 5 cm (20 x 20 free truth cells,
// centres at 0.025 + 0.05 i), start at (0.5125, 0.5125), so map cell edges lie at world
// 0.0125 + 0.05 k: a quarter cell off the truth raster. Each truth centre falls in exactly one map
// cell; truth cells 0..18 along an axis fall into map cells wholly inside the room, truth cell 19
// (centre 0.975) into the map cell [0.9625, 1.0125], which overlaps the wall.
#include <catch2/catch.hpp>

#include "algos/mapping/occupancy_grid.hpp"
#include "platform/sim/world.hpp"
#include "tools/common/scoring.hpp"

using namespace sae;

namespace {
constexpr float kFree = -2.0f;
constexpr float kOccupied = 2.0f;

sim::World quarter_offset_room() {
  sim::World world = sim::make_rectangle_room(1.0, 1.0, 0.05, 0.1);
  world.start = {0.5125, 0.5125, 0.0};
  return world;
}

// The ideal map at this offset: free where the map cell lies wholly inside the room, occupied
// where it overlaps a wall, unknown where `straddling_unknown` asks for the overlapping cells.
algos::OccupancyGrid ideal_map(const sim::World& world, bool straddling_unknown) {
  algos::OccupancyOptions options;
  options.resolution_m = 0.05;
  algos::OccupancyGrid map;
  REQUIRE(map.reserve(options, 40, 40, Point2{-1.0, -1.0}));
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) {
      const Point2 centre = world.start.transform(map.center_of({x, y}));
      const double lo_x = centre.x - 0.025, hi_x = centre.x + 0.025;
      const double lo_y = centre.y - 0.025, hi_y = centre.y + 0.025;
      const bool inside = lo_x >= 0.0 && hi_x <= 1.0 && lo_y >= 0.0 && hi_y <= 1.0;
      const bool overlaps_room = hi_x > 0.0 && lo_x < 1.0 && hi_y > 0.0 && lo_y < 1.0;
      if (inside)
        map.set_log_odds({x, y}, kFree);
      else if (!(straddling_unknown && overlaps_room))
        map.set_log_odds({x, y}, kOccupied);
    }
  return map;
}
}  // namespace

TEST_CASE("coverage: every free truth cell of a small room is explorable") {
  const sim::World world = quarter_offset_room();
  const tools::ExplorableArea area = tools::explorable_area(world, tools::CoverageOptions{});
  CHECK(area.cells == 400u);
  CHECK(area.area_m2 == Approx(1.0));
}

TEST_CASE("coverage: a correct map whose wall cells straddle the truth raster covers everything") {
  const sim::World world = quarter_offset_room();
  const tools::ExplorableArea area = tools::explorable_area(world, tools::CoverageOptions{});
  // The 39 truth cells of the last row and column fall into occupied map cells that overlap
  // the wall: explored correctly, so they count (a free-only count would give 361 / 400).
  CHECK(tools::coverage(world, area, ideal_map(world, false)) == Approx(1.0));
}

TEST_CASE("coverage: unknown never counts, a wrongly occupied cell does not count") {
  const sim::World world = quarter_offset_room();
  const tools::ExplorableArea area = tools::explorable_area(world, tools::CoverageOptions{});
  // The straddling map cells left unknown: the 39 truth cells in them are not covered.
  CHECK(tools::coverage(world, area, ideal_map(world, true)) == Approx(361.0 / 400.0));
  // One occupied map cell in the middle of the room, far from any wall: the one truth cell whose
  // centre lies in it is not covered.
  algos::OccupancyGrid map = ideal_map(world, false);
  const Point2 room_centre_in_map = world.start.inverse().transform({0.525, 0.525});
  map.set_log_odds(map.cell_at(room_centre_in_map), kOccupied);
  CHECK(tools::coverage(world, area, map) == Approx(399.0 / 400.0));
}
