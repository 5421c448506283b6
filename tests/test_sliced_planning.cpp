// The planners' passes sliced over ticks (issue 13): a travel plan (costmap update, A*, the
// relaxed retry and the rebuild that restores the margin), the flood of reachable cells and the
// GGS route. Each is checked against an independent computation on seeded random grids: the
// whole-grid costmap build, a textbook breadth-first flood, and the same planner run in one go,
// and each slice's work is checked against the slice settings.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdint>
#include <deque>
#include <random>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/astar.hpp"
#include "algos/planning/costmap.hpp"
#include "algos/planning/frontier_detector.hpp"
#include "fsm/planners/frontier_explorer.hpp"
#include "fsm/planners/ggs_planner.hpp"
#include "fsm/planners/travel_planner.hpp"
#include "tests/test_planning_grids.hpp"

using namespace sae;

namespace {

constexpr int kWidth = 120;
constexpr int kHeight = 90;

// Free space with random wall segments, boxes and unknown patches (0.05 m cells).
algos::OccupancyGrid random_grid(std::uint32_t seed) {
  algos::OccupancyGrid g = test::free_grid(kWidth, kHeight);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> px(0, kWidth - 1), py(0, kHeight - 1), len(3, 40);
  for (int k = 0; k < 14; ++k) {
    const int x0 = px(rng), y0 = py(rng), l = len(rng);
    const bool horizontal = (rng() & 1u) != 0;
    for (int i = 0; i < l; ++i) {
      const algos::CellIndex c =
          horizontal ? algos::CellIndex{x0 + i, y0} : algos::CellIndex{x0, y0 + i};
      if (g.contains(c)) g.set_log_odds(c, 2.0f);
    }
  }
  for (int k = 0; k < 4; ++k) {
    const int x0 = px(rng), y0 = py(rng), w = len(rng) / 3, h = len(rng) / 3;
    const float value = k % 2 == 0 ? 2.0f : 0.0f;  // a box, or an unknown patch
    for (int y = y0; y < y0 + h; ++y)
      for (int x = x0; x < x0 + w; ++x)
        if (g.contains({x, y})) g.set_log_odds({x, y}, value);
  }
  return g;
}

Point2 random_free_point(const algos::OccupancyGrid& g, const algos::Costmap& costmap,
                         std::mt19937& rng) {
  std::uniform_int_distribution<int> px(0, kWidth - 1), py(0, kHeight - 1);
  for (int attempt = 0; attempt < 10000; ++attempt) {
    const algos::CellIndex c{px(rng), py(rng)};
    if (!costmap.lethal(c)) return g.center_of(c);
  }
  FAIL("no free cell");
  return {};
}

// A random_grid, its costmap (default options) and the generator a case draws its free points
// from.
struct RandomWorld {
  algos::OccupancyGrid grid;
  algos::Costmap costmap;
  std::mt19937 rng;
  RandomWorld(std::uint32_t grid_seed, std::uint32_t point_seed)
      : grid(random_grid(grid_seed)), rng(point_seed) {
    REQUIRE(test::build_costmap(costmap, grid));
  }
};

void check_costs_equal(const algos::Costmap& got, const algos::Costmap& expected) {
  REQUIRE(got.cell_count() == expected.cell_count());
  std::size_t differing = 0;
  for (std::size_t i = 0; i < got.cell_count(); ++i)
    if (got.cost_at(i) != expected.cost_at(i)) ++differing;
  CHECK(differing == 0);
}

struct Whole {
  algos::SearchStatus status;
  double length_m = 0.0;
};

// The oracle: the costmap built in one go and one A* on it (the robot's cell is never lethal
// here, so no way out of the lethal band is involved).
Whole whole_plan(const algos::OccupancyGrid& g, const algos::CostmapOptions& options, Point2 from,
                 Point2 to) {
  algos::Costmap costmap;
  REQUIRE(test::build_costmap(costmap, g, options));
  algos::GridPlanner planner;
  REQUIRE(planner.reserve(algos::AstarOptions{}, g.cell_count()));
  algos::SearchStatus s = planner.begin(costmap, costmap.cell_at(from), costmap.cell_at(to));
  while (s == algos::SearchStatus::running) s = planner.step(1000000);
  Whole w;
  w.status = s;
  if (s == algos::SearchStatus::found)
    w.length_m = planner.summarize_path(costmap.cell_at(to)).length_m;
  return w;
}

}  // namespace

TEST_CASE("a sliced plan finds the path of the whole plan, and no slice passes its settings") {
  for (std::uint32_t seed = 1; seed <= 12; ++seed) {
    const algos::OccupancyGrid g = random_grid(seed);
    fsm::FrontierExplorerOptions options;
    options.relaxed_margin_m = -1.0;
    options.costmap_cells_per_step = 1000;
    fsm::FrontierExplorer explorer;
    REQUIRE(explorer.reserve(options, g));
    algos::Costmap reference;
    REQUIRE(test::build_costmap(reference, g, options.costmap));
    std::mt19937 rng(seed * 7919u);
    const std::size_t max_expansions = 1 + seed * 37;
    // The escape window's breadth-first search is part of a search's start.
    const std::size_t escape_window = 41 * 41;
    for (int trial = 0; trial < 4; ++trial) {
      const Point2 from = random_free_point(g, reference, rng);
      const Point2 to = random_free_point(g, reference, rng);
      const Whole expected = whole_plan(g, options.costmap, from, to);
      std::uint64_t work = 0;
      algos::SearchStatus status = algos::SearchStatus::idle;
      // A costmap slice stops after the whole row that reaches the limit; a search slice
      // expands at most max_expansions cells; the first call is a slice like the others.
      const std::uint64_t slice_bound =
          std::max<std::uint64_t>(options.costmap_cells_per_step + kWidth, max_expansions) +
          escape_window;
      bool done =
          explorer.begin_plan(g, Pose2{from.x, from.y, 0.0}, to, max_expansions, work, status);
      CHECK(work <= slice_bound);
      std::size_t slices = 1;
      while (!done) {
        const std::uint64_t before = work;
        done = explorer.continue_plan(max_expansions, work, status);
        ++slices;
        CHECK(work - before <= slice_bound);
        REQUIRE(slices < 1000000);
      }
      INFO("seed " << seed << " trial " << trial);
      REQUIRE(status == expected.status);
      if (trial == 0) CHECK(slices > 2);  // the first plan builds the whole costmap in slices
      if (status != algos::SearchStatus::found) continue;
      // The same search on the same costs: the same path (A* breaks ties deterministically).
      CHECK(explorer.path_length_m() == expected.length_m);
      REQUIRE(explorer.path().size() >= 1);
      CHECK(distance(explorer.path()[0], g.center_of(g.cell_at(from))) < 1e-9);
      CHECK(distance(explorer.path()[explorer.path().size() - 1], g.center_of(g.cell_at(to))) <
            1e-9);
    }
    check_costs_equal(explorer.costmap(), reference);
  }
}

TEST_CASE("a sliced plan's relaxed retry finds the door, then the margin is rebuilt in slices") {
  const algos::OccupancyGrid g = test::door_grid();
  fsm::FrontierExplorerOptions options;
  options.relaxed_margin_m = 0.0;
  options.costmap_cells_per_step = 1000;
  fsm::FrontierExplorer explorer;
  REQUIRE(explorer.reserve(options, g));
  std::uint64_t work = 0;
  algos::SearchStatus status = algos::SearchStatus::idle;
  bool done = explorer.begin_plan(g, Pose2{1.0, 1.0, 0.0}, Point2{3.0, 1.0}, 50, work, status);
  std::size_t slices = 1;
  while (!done) {
    done = explorer.continue_plan(50, work, status);
    ++slices;
  }
  REQUIRE(status == algos::SearchStatus::found);
  CHECK(explorer.relaxed_plans() == 1);
  // Three costmap passes of 3200 cells at 1000 (+ a row of 80) per slice, and the searches.
  CHECK(slices >= 3 * 3);
  bool through_door = false;
  for (const Point2& q : explorer.path())
    through_door = through_door || (std::fabs(q.x - 2.0) < 0.1 && std::fabs(q.y - 1.0) < 0.05);
  CHECK(through_door);
  algos::Costmap reference;
  REQUIRE(test::build_costmap(reference, g, options.costmap));
  check_costs_equal(explorer.costmap(), reference);
  CHECK(explorer.costmap().lethal(explorer.costmap().cell_at({2.025, 1.0})));
}

TEST_CASE("a plan dropped in any stage leaves a costmap the next plan makes current") {
  const algos::OccupancyGrid g = test::door_grid();
  algos::Costmap reference;
  fsm::FrontierExplorerOptions options;
  options.relaxed_margin_m = 0.0;
  options.costmap_cells_per_step = 1000;
  REQUIRE(reference.reserve(options.costmap, g));
  // Drop after k slices, for every k up to the plan's end: in the update, the search, the
  // relaxed rebuild, the relaxed search and the rebuild that restores the margin.
  for (int drop_after = 0; drop_after < 40; ++drop_after) {
    INFO("dropped after " << drop_after << " slices");
    fsm::FrontierExplorer explorer;
    REQUIRE(explorer.reserve(options, g));
    algos::OccupancyGrid live = g;
    std::uint64_t work = 0;
    algos::SearchStatus status = algos::SearchStatus::idle;
    bool done = explorer.begin_plan(live, Pose2{1.0, 1.0, 0.0}, Point2{3.0, 1.0}, 50, work, status);
    for (int k = 0; k < drop_after && !done; ++k) done = explorer.continue_plan(50, work, status);
    // The map changes meanwhile (a new snapshot): a box in the middle becomes occupied.
    for (int y = 5; y < 9; ++y)
      for (int x = 10; x < 14; ++x) live.set_log_odds({x, y}, 2.0f);
    explorer.note_changes(algos::CellBox{10, 5, 13, 8});
    explorer.abandon_plan();
    CHECK_FALSE(explorer.planning());
    // The next plan (to a reachable point on this side of the wall) brings the costmap up to date.
    done = explorer.begin_plan(live, Pose2{1.0, 1.0, 0.0}, Point2{0.3, 1.5}, 50, work, status);
    while (!done) done = explorer.continue_plan(50, work, status);
    CHECK(status == algos::SearchStatus::found);
    REQUIRE(reference.build(live) == algos::Costmap::BuildResult::built);
    check_costs_equal(explorer.costmap(), reference);
  }
}

TEST_CASE("the sliced flood finds exactly the cells a textbook breadth-first search reaches") {
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    RandomWorld world(100 + seed, seed);
    auto& [g, costmap, rng] = world;
    const algos::CellIndex start = costmap.cell_at(random_free_point(g, costmap, rng));
    // Oracle: 8-connected over non-lethal cells, a diagonal step only when both orthogonal
    // cells beside it are non-lethal.
    std::vector<char> seen(g.cell_count(), 0);
    std::deque<algos::CellIndex> queue{start};
    seen[costmap.index(start)] = 1;
    std::size_t expected_count = 1;
    while (!queue.empty()) {
      const algos::CellIndex c = queue.front();
      queue.pop_front();
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (dx == 0 && dy == 0) continue;
          const algos::CellIndex n{c.x + dx, c.y + dy};
          if (!costmap.contains(n) || costmap.lethal(n) || seen[costmap.index(n)]) continue;
          if (dx != 0 && dy != 0 &&
              (costmap.lethal({c.x + dx, c.y}) || costmap.lethal({c.x, c.y + dy})))
            continue;
          seen[costmap.index(n)] = 1;
          ++expected_count;
          queue.push_back(n);
        }
    }
    fsm::ReachableCells reach;
    REQUIRE(reach.reserve(g.cell_count()));
    std::uint64_t work = 0;
    REQUIRE(reach.begin_flood(costmap, start, work) == fsm::ReachableCells::FloodResult::flooded);
    const std::size_t slice = seed * 53;
    std::size_t slices = 0;
    for (;;) {
      const std::uint64_t before = work;
      const bool done = reach.step_flood(slice, work);
      CHECK(work - before <= slice);
      ++slices;
      if (done) break;
      REQUIRE(slices < 1000000);
    }
    CHECK(slices >= expected_count / slice);
    CHECK(reach.reachable_count() == expected_count);
    std::size_t differing = 0;
    for (std::size_t i = 0; i < g.cell_count(); ++i)
      if (reach.reachable(g.cell_of_index(i)) != (seen[i] != 0)) ++differing;
    CHECK(differing == 0);
  }
}

TEST_CASE("a GGS route planned in slices is the route planned in one go") {
  for (std::uint32_t seed = 1; seed <= 8; ++seed) {
    RandomWorld world(200 + seed, seed);
    auto& [g, costmap, rng] = world;
    FixedVector<fsm::SnapshotKeyframe> keyframes(64);
    for (std::uint32_t i = 0; i < 40; ++i) {
      fsm::SnapshotKeyframe k;
      k.id = i;
      const Point2 p = random_free_point(g, costmap, rng);
      k.pose = Pose2{p.x, p.y, 0.0};
      keyframes.push_back(k);
    }
    const Point2 robot = keyframes[0].pose.position();
    fsm::GgsOptions o;
    o.snap_radius_m = 0.5;
    o.vertex_skip_distance_m = 0.5;
    fsm::GgsPlanner whole, sliced;
    REQUIRE(whole.reserve(o, g.cell_count()));
    REQUIRE(sliced.reserve(o, g.cell_count()));
    std::uint64_t work_whole = 0, work_sliced = 0;
    const fsm::GgsOutcome expected = whole.plan(costmap, keyframes, robot, work_whole);
    fsm::GgsOutcome outcome = sliced.begin(costmap, keyframes, robot, work_sliced);
    std::size_t slices = 0;
    while (outcome == fsm::GgsOutcome::running) {
      outcome = sliced.step(97, work_sliced);
      REQUIRE(++slices < 1000000);
    }
    INFO("seed " << seed);
    CHECK(outcome == expected);
    CHECK(slices > 10);
    CHECK(work_sliced == work_whole);
    REQUIRE(sliced.route().size() == whole.route().size());
    CHECK(sliced.clockwise_points() == whole.clockwise_points());
    for (std::size_t i = 0; i < whole.route().size(); ++i) {
      CHECK(sliced.route()[i].x == whole.route()[i].x);
      CHECK(sliced.route()[i].y == whole.route()[i].y);
    }
  }
}

TEST_CASE("a travel plan snaps an unreachable target and survives a plan dropped under it") {
  // A free 4 m x 2 m room with a 0.6 m occupied block at (3.0, 1.0).
  algos::OccupancyOptions o;
  algos::OccupancyGrid g;
  REQUIRE(g.reserve(o, 80, 40, Point2{0.0, 0.0}));
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 80; ++x)
      g.set_log_odds({x, y}, x >= 54 && x < 66 && y >= 14 && y < 26 ? 2.0f : -2.0f);
  fsm::FrontierExplorerOptions options;
  options.costmap_cells_per_step = 1000;
  fsm::FrontierExplorer explorer;
  REQUIRE(explorer.reserve(options, g));
  fsm::ReachableCells reach;
  REQUIRE(reach.reserve(g.cell_count()));
  fsm::TravelSlice slice;
  slice.max_expansions = 100;
  slice.max_cells = 500;
  const Pose2 robot{0.5, 1.0, 0.0};
  std::uint64_t work = 0;

  // The target in the block's centre: no path; the nearest reachable cell within 1 m instead,
  // just outside the lethal band (0.22 m) round the block: past its top or bottom face (its
  // centre is 0.3 m from them, 0.3 m + 0.22 m + half a cell at most from the cell found).
  fsm::TravelPlanner travel;
  travel.begin(Point2{3.0, 1.0}, 1.0);
  fsm::TravelPlanner::Progress p = fsm::TravelPlanner::Progress::running;
  std::size_t steps = 0;
  while (p == fsm::TravelPlanner::Progress::running && steps < 100000) {
    p = travel.step(explorer, reach, g, robot, slice, work);
    ++steps;
  }
  REQUIRE(p == fsm::TravelPlanner::Progress::found);
  CHECK(travel.snapped_plans() == 1);
  const Point2 end = explorer.path()[explorer.path().size() - 1];
  CHECK(distance(end, Point2{3.0, 1.0}) <= 0.3 + 0.22 + 0.025 * std::sqrt(2.0) + 1e-9);
  CHECK_FALSE(explorer.costmap().lethal(explorer.costmap().cell_at(end)));
  CHECK(std::fabs(end.y - 1.0) > 0.3 + 0.22 - 1e-9);

  // A plan to a reachable target, dropped under the travel planner after one slice (an
  // evaluation began): the travel plan starts its plan again and still ends at the target.
  slice.max_expansions = 10;
  travel.begin(Point2{3.5, 1.9}, 1.0);
  REQUIRE(travel.step(explorer, reach, g, robot, slice, work) ==
          fsm::TravelPlanner::Progress::running);
  REQUIRE(explorer.planning());
  explorer.abandon_plan();
  p = fsm::TravelPlanner::Progress::running;
  for (steps = 0; p == fsm::TravelPlanner::Progress::running && steps < 100000; ++steps)
    p = travel.step(explorer, reach, g, robot, slice, work);
  REQUIRE(p == fsm::TravelPlanner::Progress::found);
  CHECK(travel.snapped_plans() == 1);  // not snapped this time
  const Point2 end2 = explorer.path()[explorer.path().size() - 1];
  CHECK(distance(end2, g.center_of(g.cell_at({3.5, 1.9}))) < 1e-9);
}

namespace {
struct DetectionResult {
  algos::FrontierStatus status;
  std::vector<std::vector<std::uint32_t>> frontiers;  // per frontier, in output order: its cells
  std::vector<std::uint32_t> keys;      // per frontier: min cell index, BFS distance, reached-from
  std::vector<std::int32_t> distances;  // per cell: the outer BFS distance (-1 outside R)
};

DetectionResult result_of(const algos::FrontierDetector& d, const algos::OccupancyGrid& g,
                          algos::FrontierStatus status) {
  DetectionResult r;
  r.status = status;
  for (const algos::Frontier& f : d.frontiers()) {
    std::vector<std::uint32_t> cells;
    for (std::size_t k = 0; k < f.cell_count; ++k)
      cells.push_back(static_cast<std::uint32_t>(g.index(d.frontier_cell(f, k))));
    std::sort(cells.begin(), cells.end());
    r.frontiers.push_back(cells);
    r.keys.push_back(f.min_cell_index);
    r.keys.push_back(f.bfs_distance_cells);
    r.keys.push_back(static_cast<std::uint32_t>(g.index(f.reached_from)));
  }
  for (std::size_t i = 0; i < g.cell_count(); ++i)
    r.distances.push_back(
        d.bfs_distance({static_cast<int>(i % kWidth), static_cast<int>(i / kWidth)}));
  return r;
}

bool operator==(const DetectionResult& a, const DetectionResult& b) {
  return a.status == b.status && a.frontiers == b.frontiers && a.keys == b.keys &&
         a.distances == b.distances;
}
}  // namespace

TEST_CASE("a full frontier detection in slices equals the detection in one call") {
  algos::FrontierOptions options;
  options.min_frontier_size_m = 0.1;
  options.max_frontier_cells = 3000;
  for (std::uint32_t seed = 1; seed <= 30; ++seed) {
    RandomWorld world(seed, seed);
    auto& [g, costmap, rng] = world;
    const algos::CellIndex robot = g.cell_at(random_free_point(g, costmap, rng));
    algos::FrontierDetector whole;
    REQUIRE(whole.reserve(options, kWidth, kHeight));
    const DetectionResult expected = result_of(whole, g, whole.detect(g, robot));
    for (const std::size_t max_work :
         {std::size_t{1}, std::size_t{37}, std::size_t{600}, std::size_t{5000}}) {
      INFO("seed " << seed << " slice " << max_work);
      algos::FrontierDetector sliced;
      REQUIRE(sliced.reserve(options, kWidth, kHeight));
      algos::FrontierStatus status = algos::FrontierStatus::ok;
      std::size_t steps = 0;
      if (!sliced.begin_detect(g, robot, status)) {
        bool done = false;
        while (!done) {
          std::uint64_t work = 0;
          done = sliced.step(g, max_work, work, status);
          ++steps;
          // A slice stops once its work reaches max_work; a frontier is grown whole (at most
          // max_frontier_cells cells), the one step it may overrun by.
          REQUIRE(work <= max_work + 1 + options.max_frontier_cells);
          REQUIRE(sliced.detecting() == !done);
          REQUIRE(steps < 200000);
        }
      }
      CHECK(result_of(sliced, g, status) == expected);
      if (max_work == 1) CHECK(steps > 100);
    }
  }
}

TEST_CASE(
    "a grid edited between the slices of a detection: the next update with the edits' box "
    "equals a fresh full detection") {
  algos::FrontierOptions options;
  options.min_frontier_size_m = 0.1;
  std::size_t edited_mid_detection = 0;
  for (std::uint32_t seed = 1; seed <= 30; ++seed) {
    RandomWorld world(100 + seed, seed);
    auto& [g, costmap, rng] = world;
    const algos::CellIndex robot = g.cell_at(random_free_point(g, costmap, rng));
    algos::FrontierDetector sliced;
    REQUIRE(sliced.reserve(options, kWidth, kHeight));
    algos::FrontierStatus status = algos::FrontierStatus::ok;
    algos::CellBox edits;
    std::uniform_int_distribution<int> px(0, kWidth - 1), py(0, kHeight - 1), kind(0, 2);
    if (!sliced.begin_detect(g, robot, status)) {
      std::uint64_t work = 0;
      while (!sliced.step(g, 400, work, status)) {
        // A new snapshot lands between two slices: a few cells change state anywhere.
        const algos::CellIndex c{px(rng), py(rng)};
        if (c == robot) continue;
        const int k = kind(rng);
        g.set_log_odds(c, k == 0 ? -2.0f : k == 1 ? 2.0f : 0.0f);
        edits.include(c);
        ++edited_mid_detection;
      }
    }
    INFO("seed " << seed);
    const algos::FrontierStatus updated = sliced.update(g, robot, edits);
    algos::FrontierDetector fresh;
    REQUIRE(fresh.reserve(options, kWidth, kHeight));
    const algos::FrontierStatus expected = fresh.detect(g, robot);
    REQUIRE(updated == expected);
    // Frontier cells and R must agree; BFS distances of kept cells may be those of the earlier
    // search (see the detector's header), so only membership of R is compared.
    const DetectionResult a = result_of(sliced, g, updated), b = result_of(fresh, g, expected);
    std::vector<std::vector<std::uint32_t>> fa = a.frontiers, fb = b.frontiers;
    std::sort(fa.begin(), fa.end());
    std::sort(fb.begin(), fb.end());
    CHECK(fa == fb);
    for (std::size_t i = 0; i < a.distances.size(); ++i)
      REQUIRE((a.distances[i] >= 0) == (b.distances[i] >= 0));
  }
  CHECK(edited_mid_detection > 100);
}

TEST_CASE(
    "an evaluation whose frontier detection runs in slices chooses the goal of the "
    "evaluation in one go, and no call passes its slices") {
  std::size_t sliced_detections = 0;
  for (std::uint32_t seed = 1; seed <= 12; ++seed) {
    const algos::OccupancyGrid g = random_grid(200 + seed);
    fsm::FrontierExplorerOptions whole_options;
    whole_options.costmap_cells_per_step = 1000000000;
    whole_options.frontier_cells_per_step = 1000000000;
    fsm::FrontierExplorerOptions sliced_options;
    sliced_options.costmap_cells_per_step = 1000;
    sliced_options.frontier_cells_per_step = 100;
    fsm::FrontierExplorer whole, sliced;
    REQUIRE(whole.reserve(whole_options, g));
    REQUIRE(sliced.reserve(sliced_options, g));
    algos::Costmap reference;
    REQUIRE(test::build_costmap(reference, g, whole_options.costmap));
    std::mt19937 rng(seed * 104729u);
    const Point2 at = random_free_point(g, reference, rng);
    const Pose2 robot{at.x, at.y, 0.5};
    std::uint64_t whole_work = 0;
    const fsm::ExplorerOutcome expected =
        whole.evaluate(g, robot, algos::PreviousGoal{}, 0.0, whole_work);

    const std::size_t max_expansions = 500;
    // Per call: a costmap slice (it ends with the row that reaches its limit), a detection slice
    // (one frontier grown whole may overrun it), the viewpoints' candidates and the escape
    // window's search when they follow in the same call, and a search slice.
    const algos::FrontierOptions& fo = sliced_options.frontiers;
    const std::uint64_t slice_bound =
        sliced_options.costmap_cells_per_step + kWidth + sliced_options.frontier_cells_per_step +
        1 + fo.max_frontier_cells + sliced_options.viewpoints.max_candidates_total + 41 * 41 +
        max_expansions;
    std::uint64_t work = 0;
    fsm::ExplorerOutcome outcome = fsm::ExplorerOutcome::not_ready;
    bool done = sliced.begin_evaluation(g, algos::CellBox{0, 0, kWidth - 1, kHeight - 1}, robot,
                                        algos::PreviousGoal{}, 0.0, work, outcome);
    CHECK(work <= slice_bound);
    std::size_t calls = 1;
    bool detection_sliced = false;
    while (!done) {
      detection_sliced = detection_sliced || sliced.detector().detecting();
      const std::uint64_t before = work;
      done = sliced.continue_evaluation(max_expansions, work, outcome);
      ++calls;
      CHECK(work - before <= slice_bound);
      REQUIRE(calls < 100000);
    }
    INFO("seed " << seed);
    REQUIRE(outcome == expected);
    if (detection_sliced) ++sliced_detections;
    if (outcome != fsm::ExplorerOutcome::selected) continue;
    CHECK(distance(sliced.goal().pose.position(), whole.goal().pose.position()) < 1e-12);
    CHECK(sliced.path_length_m() == whole.path_length_m());
  }
  CHECK(sliced_detections >= 10);
}
