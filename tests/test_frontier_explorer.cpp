// The frontier explorer's own rules on hand-drawn grids: the way out of the lethal band when the
// robot stands where the inflated map leaves it no step (a tight spot, or walls a correction moved
// in around it).
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/costmap.hpp"
#include "fsm/planners/frontier_explorer.hpp"
#include "tests/test_planning_grids.hpp"

using namespace sae;

namespace {
// 4 m x 2 m at 5 cm, all free, with a channel between two wall rows from x = 1.5 m to 2.5 m.
// `lower_row` and `upper_row` are the wall rows (cell centres at y = 0.025 + 0.05 * row).
algos::OccupancyGrid channel(int lower_row, int upper_row) {
  algos::OccupancyGrid g = test::unknown_grid(80, 40);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 80; ++x) {
      const bool wall = (y == lower_row || y == upper_row) && x >= 30 && x < 50;
      g.set_log_odds({x, y}, wall ? 2.0f : -2.0f);
    }
  return g;
}

struct Plan {
  algos::SearchStatus status;
  std::vector<Point2> path;
  std::uint64_t escapes;
};

Plan plan(const algos::OccupancyGrid& g, double escape_radius_m) {
  fsm::FrontierExplorerOptions options;
  options.escape_radius_m = escape_radius_m;
  options.relaxed_margin_m = -1.0;  // the escape alone (the relaxed retry is tested below)
  fsm::FrontierExplorer explorer;
  REQUIRE(explorer.reserve(options, g));
  std::uint64_t work = 0;
  // The robot in the channel nearer its left end; the goal 1.7 m to its left in the open.
  Plan p;
  p.status = explorer.plan_to(g, Pose2{1.8, 1.0, 0.0}, Point2{0.1, 1.0}, work);
  for (const Point2& q : explorer.path()) p.path.push_back(q);
  p.escapes = explorer.escapes();
  return p;
}
}  // namespace

TEST_CASE("a robot inside the lethal band with no step out leaves through where it fits") {
  // Walls at rows 15 and 24 (y = 0.775 and 1.225 m): the channel's centre cells are 0.2 m from a
  // wall, inside the 0.22 m lethal radius (footprint 0.17 + margin 0.05) but wide enough for the
  // 0.17 m footprint itself; every neighbour of the robot's cell is lethal too.
  const algos::OccupancyGrid g = channel(15, 24);
  const Plan stuck = plan(g, 0.0);
  CHECK(stuck.status != algos::SearchStatus::found);  // the old behaviour: no path at all
  const Plan out = plan(g, 1.0);
  REQUIRE(out.status == algos::SearchStatus::found);
  CHECK(out.escapes == 1);
  REQUIRE(out.path.size() >= 2);
  CHECK(distance(out.path.front(), Point2{1.8, 1.0}) < 0.05);  // starts at the robot
  CHECK(distance(out.path.back(), Point2{0.1, 1.0}) < 0.05);
  // Inside the channel the path keeps to the cells the footprint fits in (y within 0.025 m of
  // the centre line) and leaves by the end nearer in steps (x = 1.5 m; the way out is the
  // nearest, whatever the goal).
  for (const Point2& q : out.path) {
    if (q.x > 1.5 && q.x < 2.5) CHECK(std::fabs(q.y - 1.0) <= 0.026);
    CHECK(q.x <= 1.85);
  }
}

TEST_CASE("no way out where the footprint itself does not fit") {
  // Walls at rows 16 and 23: the channel's best cells are 0.15 m from a wall, less than the
  // footprint radius: nothing to escape through, and the search fails as before.
  const Plan p = plan(channel(16, 23), 1.0);
  CHECK(p.status != algos::SearchStatus::found);
  CHECK(p.escapes == 0);
}

TEST_CASE(
    "a plan the margin closes is tried again on the bare footprint, then the margin returns") {
  // A wall across x = 2.0 m with a 0.4 m door (rows 16-23): the door's centre cells are 0.2 m
  // from the jambs, lethal with the 0.05 m margin, passable for the 0.17 m footprint.
  algos::OccupancyGrid g = test::door_grid();
  for (const double relaxed : {-1.0, 0.0}) {
    fsm::FrontierExplorerOptions options;
    options.relaxed_margin_m = relaxed;
    fsm::FrontierExplorer explorer;
    REQUIRE(explorer.reserve(options, g));
    std::uint64_t work = 0;
    const auto status = explorer.plan_to(g, Pose2{1.0, 1.0, 0.0}, Point2{3.0, 1.0}, work);
    if (relaxed < 0.0) {
      CHECK(status == algos::SearchStatus::no_path);
      CHECK(explorer.relaxed_plans() == 0);
    } else {
      REQUIRE(status == algos::SearchStatus::found);
      CHECK(explorer.relaxed_plans() == 1);
      bool through_door = false;
      for (const Point2& q : explorer.path())
        through_door = through_door || (std::fabs(q.x - 2.0) < 0.1 && std::fabs(q.y - 1.0) < 0.05);
      CHECK(through_door);
    }
    // Either way the costmap is back to the configured margin: the door centre is lethal again.
    CHECK(explorer.costmap().lethal(explorer.costmap().cell_at({2.025, 1.0})));
  }
}

TEST_CASE("a path sent ticks after its plan began starts where the robot has got to") {
  // All free: the plan from (0.5, 1.0) to (3.5, 1.0) is the straight row of cell centres y = 1.025.
  const algos::OccupancyGrid g = channel(-1, -1);
  fsm::FrontierExplorerOptions options;
  fsm::FrontierExplorer explorer;
  REQUIRE(explorer.reserve(options, g));
  std::uint64_t work = 0;
  REQUIRE(explorer.plan_to(g, Pose2{0.5, 1.0, 0.0}, Point2{3.5, 1.0}, work) ==
          algos::SearchStatus::found);
  const std::vector<Point2> full(explorer.path().begin(), explorer.path().end());
  REQUIRE(full.size() > 10);
  CHECK(full.front().x == Approx(0.525));
  // Still at the start: nothing is dropped.
  explorer.start_path_at({0.5, 1.0});
  CHECK(explorer.path().size() == full.size());
  // 1.0 m on, 3 cm off the row: the path now begins at the waypoint nearest the robot, x = 1.5 m
  // give or take half the 0.15 m spacing, and still ends at the goal.
  explorer.start_path_at({1.5, 1.0});
  REQUIRE(explorer.path().size() < full.size());
  CHECK(std::abs(explorer.path()[0].x - 1.5) <= 0.08);
  CHECK(explorer.path()[explorer.path().size() - 1].x == Approx(full.back().x));
  // A robot beside the path's start, 0.4 m off it: the waypoints further along than the robot can
  // have driven are not taken for it, whatever their distance.
  REQUIRE(explorer.plan_to(g, Pose2{0.5, 1.0, 0.0}, Point2{3.5, 1.0}, work) ==
          algos::SearchStatus::found);
  explorer.start_path_at({0.52, 1.4});
  CHECK(explorer.path().size() == full.size());
}
