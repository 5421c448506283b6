#include <catch2/catch.hpp>
#include <cmath>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/astar.hpp"
#include "algos/planning/blacklist.hpp"
#include "algos/planning/costmap.hpp"
#include "algos/planning/frontier_cost.hpp"
#include "algos/planning/frontier_detector.hpp"
#include "algos/planning/viewpoint.hpp"
#include "tests/refusal_check.hpp"
#include "tests/test_planning_grids.hpp"

using namespace sae;
using namespace sae::algos;

namespace {
// 10 m x 5 m at 5 cm, all free, unknown strips x < 20 and x >= 180: two frontiers, one each side.
struct Scene {
  OccupancyGrid grid;
  Costmap costmap;
  FrontierDetector detector;
  GridPlanner planner;
  FrontierSelector selector;
  Blacklist blacklist;
  FixedVector<Viewpoint> viewpoints{8};
  Pose2 robot;

  explicit Scene(bool wall = false, FrontierCostOptions co = FrontierCostOptions{}) {
    OccupancyOptions o;
    o.resolution_m = 0.05;
    REQUIRE(grid.reserve(o, 200, 100, Point2{0.0, 0.0}));
    for (int y = 0; y < 100; ++y)
      for (int x = 20; x < 180; ++x) grid.set_log_odds({x, y}, -2.0f);
    if (wall)
      for (int y = 0; y < 100; ++y) grid.set_log_odds({120, y}, 2.0f);
    REQUIRE(test::build_costmap(costmap, grid));
    REQUIRE(detector.reserve(FrontierOptions{}, 200, 100));
    REQUIRE(detector.detect(grid, {100, 50}) == FrontierStatus::ok);
    REQUIRE(planner.reserve(AstarOptions{}, costmap.cell_count()));
    REQUIRE(selector.reserve(co, 8));
    REQUIRE(blacklist.reserve(BlacklistOptions{}));
    robot = {grid.center_of({100, 50}).x, grid.center_of({100, 50}).y, 0.0};
  }
  std::size_t frontier_at_x(int x) const {
    for (std::size_t i = 0; i < detector.frontier_count(); ++i)
      if (detector.frontier_cell(detector.frontier(i), 0).x == x) return i;
    FAIL("no frontier at x");
    return 0;
  }
  Viewpoint make(CellIndex c, double yaw, std::size_t frontier) const {
    Viewpoint v;
    v.status = ViewpointStatus::valid;
    v.cell = c;
    v.pose = {grid.center_of(c).x, grid.center_of(c).y, yaw};
    v.frontier_index = static_cast<std::uint16_t>(frontier);
    return v;
  }
  // V0: 2 m ahead (+x) facing +x; V1: 1.5 m behind facing -x.
  void add_two() {
    viewpoints.clear();
    viewpoints.push_back(make({140, 50}, 0.0, frontier_at_x(180)));
    viewpoints.push_back(make({70, 50}, kPi, frontier_at_x(19)));
  }
  Selection run(const PreviousGoal& previous = PreviousGoal{}) {
    return selector.select(costmap, planner, robot, viewpoints, detector, previous, blacklist);
  }
};
}  // namespace

TEST_CASE("frontier cost: hand-computed costs in the robot frame") {
  Scene s;
  REQUIRE(s.detector.frontier_count() == 2);
  s.add_two();
  const Selection sel = s.run();
  REQUIRE(sel.outcome == SelectionOutcome::selected);
  CHECK(sel.viewpoint_index == 0);
  const auto& c = s.selector.costs();
  REQUIRE(c.size() == 2);
  // V0: L = 40 cells = 2.0 m straight ahead, no turning, I = 1: C = 2 + 0 + 1.
  CHECK(c[0].outcome == CandidateOutcome::selectable);
  CHECK(c[0].path_length_m == Approx(2.0));
  CHECK(c[0].turn_rad == Approx(0.0).margin(1e-12));
  CHECK(c[0].switch_indicator == 1);
  CHECK(c[0].cost_m == Approx(3.0));
  // V1: L = 1.5 m behind: first heading pi (turn pi), arrives facing -x (no second turn).
  // C = 1.5 + 0.5 * pi + 1.
  CHECK(c[1].path_length_m == Approx(1.5));
  CHECK(c[1].turn_rad == Approx(kPi));
  CHECK(c[1].cost_m == Approx(1.5 + 0.5 * kPi + 1.0));
  CHECK(sel.cost_m == Approx(3.0));

  // Robot turned around: now V1 is ahead. V0: 2 + 0.5 pi + 1; V1: 1.5 + 0 + 1.
  s.robot.yaw = kPi;
  const Selection back = s.run();
  REQUIRE(back.outcome == SelectionOutcome::selected);
  CHECK(back.viewpoint_index == 1);
  CHECK(s.selector.costs()[0].cost_m == Approx(2.0 + 0.5 * kPi + 1.0));
  CHECK(s.selector.costs()[1].cost_m == Approx(2.5));
  // Facing +y: both need a quarter turn to start; V0 ends aligned, V1 too.
  s.robot.yaw = 0.5 * kPi;
  s.run();
  CHECK(s.selector.costs()[0].turn_rad == Approx(0.5 * kPi));
  CHECK(s.selector.costs()[1].turn_rad == Approx(0.5 * kPi));
}

TEST_CASE("frontier cost: the previous goal is kept unless a switch saves more than zeta") {
  Scene s;
  s.add_two();
  PreviousGoal g;
  g.valid = true;
  g.viewpoint = s.viewpoints[1].pose.position();
  g.frontier_centroid = {100.0, 100.0};  // far away: matching by viewpoint position
  // V1 now costs 1.5 + 0.5 pi + 0 = 3.07 > 3.0: V0 still wins (the switch saves 0.07 m).
  Selection sel = s.run(g);
  CHECK(s.selector.costs()[1].switch_indicator == 0);
  CHECK(sel.viewpoint_index == 0);
  // With zeta = 2 a switch must save 2 m: V0 costs 4.0, V1 3.07.
  FrontierCostOptions co;
  co.zeta_m = 2.0;
  Scene t(false, co);
  t.add_two();
  g.viewpoint = {50.0, 50.0};
  g.frontier_centroid =
      t.detector.frontier(t.viewpoints[1].frontier_index).centroid;  // by frontier
  sel = t.run(g);
  CHECK(t.selector.costs()[1].switch_indicator == 0);
  CHECK(sel.viewpoint_index == 1);
  CHECK(sel.cost_m == Approx(1.5 + 0.5 * kPi));
}

TEST_CASE("frontier cost: outcome reasons") {
  SECTION("no frontier") {
    Scene s;
    CHECK(s.run().outcome == SelectionOutcome::no_frontier);
  }
  SECTION("no valid viewpoint") {
    Scene s;
    s.add_two();
    s.viewpoints[0].status = ViewpointStatus::no_clearance;
    s.viewpoints[1].status = ViewpointStatus::not_reachable;
    CHECK(s.run().outcome == SelectionOutcome::no_valid_viewpoint);
    CHECK(s.selector.costs()[0].outcome == CandidateOutcome::no_viewpoint);
  }
  SECTION("blacklisted") {
    Scene s;
    s.add_two();
    REQUIRE(s.blacklist.add(s.grid, s.viewpoints[0].pose.position(), 0.5, 1.0) ==
            BlacklistAddResult::added);
    Selection sel = s.run();
    CHECK(sel.outcome == SelectionOutcome::selected);
    CHECK(sel.viewpoint_index == 1);
    CHECK(s.selector.costs()[0].outcome == CandidateOutcome::blacklisted);
    REQUIRE(s.blacklist.add(s.grid, s.viewpoints[1].pose.position(), 0.5, 2.0) ==
            BlacklistAddResult::added);
    CHECK(s.run().outcome == SelectionOutcome::all_blacklisted);
  }
  SECTION("no path") {
    Scene s(true);  // wall at x = 120 between the robot and V0
    s.viewpoints.push_back(s.make({140, 50}, 0.0, 0));
    CHECK(s.run().outcome == SelectionOutcome::no_path);
    CHECK(s.selector.costs()[0].outcome == CandidateOutcome::no_path);
  }
  SECTION("capacity reached") {
    FrontierCostOptions co;
    co.max_expansions = 100;
    Scene s(false, co);
    s.add_two();
    CHECK(s.run().outcome == SelectionOutcome::capacity_reached);
    CHECK(s.selector.costs()[0].outcome == CandidateOutcome::capacity_reached);
  }
  SECTION("robot outside the map") {
    Scene s;
    s.add_two();
    s.robot.x = -5.0;
    CHECK(s.run().outcome == SelectionOutcome::invalid_robot);
  }
}

TEST_CASE("frontier cost: turn formula and options") {
  CHECK(FrontierSelector::turn_rad(0.0, 0.75 * kPi, -0.75 * kPi, kPi) == Approx(kPi));
  CHECK(FrontierSelector::turn_rad(3.0, -3.0, -3.0, -3.0) == Approx(2.0 * kPi - 6.0));
  CHECK(FrontierSelector::turn_rad(0.1, 0.1, 0.2, 0.2) == Approx(0.0).margin(1e-15));
  FrontierCostOptions o;
  CHECK(o.validate());
  o.beta_m_per_rad = -1.0;
  o.zeta_m = std::nan("");
  test::check_refusal_names(o.validate(), {"beta_m_per_rad", "zeta_m"});
}

TEST_CASE("frontier cost: sliced selection equals the one-call selection") {
  Scene s;
  s.add_two();
  const Selection whole = s.run();
  const double cost0 = s.selector.costs()[0].cost_m, cost1 = s.selector.costs()[1].cost_m;
  s.selector.begin(s.costmap, s.planner, s.robot, s.viewpoints, s.detector, PreviousGoal{},
                   s.blacklist);
  int slices = 0;
  while (!s.selector.step(200)) ++slices;
  CHECK(slices > 5);  // the field needs a few thousand expansions
  CHECK(s.selector.done());
  CHECK(s.selector.result().outcome == whole.outcome);
  CHECK(s.selector.result().viewpoint_index == whole.viewpoint_index);
  CHECK(s.selector.costs()[0].cost_m == cost0);
  CHECK(s.selector.costs()[1].cost_m == cost1);
}
