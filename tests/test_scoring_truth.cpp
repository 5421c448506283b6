// The ground-truth scorers every success figure rests on (tools/common/scoring): map accuracy,
// trajectory error and the wrong-pose rule, against values counted by hand.
//
// The room: make_rectangle_room(1, 1, 0.05, 0.1), free interior [0, 1) x [0, 1), walls 0.1 m
// thick, truth cell centres at -0.075 + 0.05 k. The map (40 x 40 at 0.05 m, origin (-1, -1) in the
// map frame) has its cell centres at -0.975 + 0.05 j, so with the start poses below every map
// cell centre lands on a truth cell centre.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "platform/sim/world.hpp"
#include "tools/common/scoring.hpp"

using namespace sae;

namespace {
constexpr float kOccupied = 2.0f;

algos::OccupancyGrid unknown_map() {
  algos::OccupancyOptions options;
  options.resolution_m = 0.05;
  algos::OccupancyGrid map;
  REQUIRE(map.reserve(options, 40, 40, Point2{-1.0, -1.0}));
  return map;
}

void occupy(algos::OccupancyGrid& map, const Point2& map_point) {
  map.set_log_odds(map.cell_at(map_point), kOccupied);
}
}  // namespace

TEST_CASE("map_accuracy: occupied cells within the tolerance of a wall, counted by hand") {
  sim::World world = sim::make_rectangle_room(1.0, 1.0, 0.05, 0.1);
  world.start = {0.5, 0.5, 0.0};  // map frame = world shifted by (0.5, 0.5)
  algos::OccupancyGrid map = unknown_map();
  // No occupied cell: nothing is wrong.
  CHECK(tools::map_accuracy(world, map, 2) == 1.0);
  // Four occupied cells on the row through world y = 0.525, by their world x centre and distance
  // to the nearest wall cell (the left wall ends at x = 0):
  //   -0.025 (on the wall, 0), 0.075 (0.075), 0.125 (0.125), 0.525 (0.475).
  occupy(map, {-0.525, 0.025});
  occupy(map, {-0.425, 0.025});
  occupy(map, {-0.375, 0.025});
  occupy(map, {0.025, 0.025});
  // Tolerance 2 cells = 0.10 m: the first two count, 2 / 4.
  CHECK(tools::map_accuracy(world, map, 2) == Approx(0.5));
  // 3 cells = 0.15 m: 0.125 counts too, 3 / 4. 0 cells: only the cell on the wall, 1 / 4.
  CHECK(tools::map_accuracy(world, map, 3) == Approx(0.75));
  CHECK(tools::map_accuracy(world, map, 0) == Approx(0.25));
  // The cells it counts as wrong at 2 cells, in the map frame: x = 0.125 and 0.525 in the world.
  const std::vector<Point2> wrong = tools::false_occupied_cells(world, map, 2);
  REQUIRE(wrong.size() == 2);
  CHECK(wrong[0].x == Approx(-0.375));
  CHECK(wrong[1].x == Approx(0.025));
}

TEST_CASE("map_accuracy: map cells are placed in the world through the rotated start pose") {
  sim::World world = sim::make_rectangle_room(1.0, 1.0, 0.05, 0.1);
  // Off centre and turned a quarter: map (mx, my) lies at world (0.3 - my, 0.5 + mx).
  world.start = {0.3, 0.5, kPi / 2.0};
  algos::OccupancyGrid map = unknown_map();
  occupy(map, {0.425, 0.025});   // world (0.275, 0.925): 0.075 from the top wall, counts
  occupy(map, {-0.225, 0.025});  // world (0.275, 0.275): 0.275 from every wall, wrong
  occupy(map, {0.425, 0.225});   // world (0.075, 0.925): 0.075 from two walls, counts
  // 2 / 3. Read without the start rotation (world = map + (0.3, 0.5)) the same cells would land
  // at (0.725, 0.525) wrong, (0.075, 0.525) right, (0.725, 0.725) wrong: 1 / 3.
  CHECK(tools::map_accuracy(world, map, 2) == Approx(2.0 / 3.0));
}

TEST_CASE("ate_rmse_m: the root mean square of position errors in the map frame") {
  // The truth in the map frame is the believed path with errors 0, 0.3 m (across) and 0.4 m
  // (along): RMS = sqrt((0 + 0.09 + 0.16) / 3) = sqrt(0.25 / 3) = 0.288675 m.
  const Pose2 start{10.0, 5.0, kPi / 2.0};
  const std::vector<Pose2> believed = {{0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {2.0, 0.0, 0.0}};
  const std::vector<Pose2> truth_map = {{0.0, 0.0, 0.3}, {1.0, 0.3, 0.0}, {2.4, 0.0, -1.0}};
  std::vector<Pose2> truth_world;
  for (const Pose2& p : truth_map) truth_world.push_back(start.compose(p));
  // Heading errors do not count (the three truth headings differ from the belief's).
  CHECK(tools::ate_rmse_m(believed, truth_world, start) == Approx(std::sqrt(0.25 / 3.0)));
  // Only the common length is compared: one pose, a 3-4-5 error of 5 m.
  const std::vector<Pose2> one = {{3.0, 4.0, 0.0}};
  CHECK(tools::ate_rmse_m(one, truth_world, start) == Approx(5.0));
  CHECK(tools::ate_rmse_m({}, truth_world, start) == 0.0);
}

TEST_CASE("pose_is_wrong: 0.3 m or 10 degrees off, in either direction, headings wrapped") {
  const Pose2 truth{1.0, 2.0, 0.5};
  const double degree = kPi / 180.0;
  const auto off = [&](double x, double y, double yaw) {
    return tools::pose_is_wrong(truth.compose({x, y, yaw}), truth);
  };
  CHECK_FALSE(off(0.0, 0.0, 0.0));
  CHECK_FALSE(off(0.29, 0.0, 0.0));
  CHECK(off(0.31, 0.0, 0.0));
  CHECK_FALSE(off(0.0, -0.29, 0.0));
  CHECK(off(0.0, -0.31, 0.0));
  // Combined: hypot(0.2, 0.2) = 0.283 inside, hypot(0.22, 0.22) = 0.311 outside.
  CHECK_FALSE(off(0.2, 0.2, 0.0));
  CHECK(off(0.22, 0.22, 0.0));
  CHECK_FALSE(off(0.0, 0.0, 9.9 * degree));
  CHECK(off(0.0, 0.0, 10.1 * degree));
  CHECK_FALSE(off(0.0, 0.0, -9.9 * degree));
  CHECK(off(0.0, 0.0, -10.1 * degree));
  // Across the +-pi seam: headings 3.10 and -3.10 rad are 0.083 rad (4.8 degrees) apart.
  CHECK_FALSE(tools::pose_is_wrong({1.0, 2.0, -3.10}, {1.0, 2.0, 3.10}));
}
