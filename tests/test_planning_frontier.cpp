#include <algorithm>
#include <catch2/catch.hpp>
#include <deque>
#include <string>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/frontier_detector.hpp"
#include "hal/support/random.hpp"
#include "tests/refusal_check.hpp"
#include "tests/test_planning_grids.hpp"

using namespace sae;
using namespace sae::algos;

namespace {
using Groups = test::FrontierGroups;

// Brute-force reference straight from the definitions in frontier_detector.hpp.
Groups reference(const OccupancyGrid& g, CellIndex start, std::size_t min_cells) {
  const int w = g.width(), h = g.height();
  std::vector<char> in_r(static_cast<std::size_t>(w * h), 0);
  std::deque<CellIndex> q{start};
  in_r[g.index(start)] = 1;
  while (!q.empty()) {
    const CellIndex c = q.front();
    q.pop_front();
    const CellIndex n4[4] = {{c.x + 1, c.y}, {c.x - 1, c.y}, {c.x, c.y + 1}, {c.x, c.y - 1}};
    for (const CellIndex& n : n4)
      if (g.contains(n) && !in_r[g.index(n)] && g.state(n) == CellState::free) {
        in_r[g.index(n)] = 1;
        q.push_back(n);
      }
  }
  std::vector<char> is_f(in_r.size(), 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (g.state({x, y}) != CellState::unknown) continue;
      const CellIndex n4[4] = {{x + 1, y}, {x - 1, y}, {x, y + 1}, {x, y - 1}};
      for (const CellIndex& n : n4)
        if (g.contains(n) && in_r[g.index(n)]) is_f[g.index({x, y})] = 1;
    }
  std::vector<char> seen(in_r.size(), 0);
  Groups out;
  for (std::size_t i = 0; i < is_f.size(); ++i) {
    if (!is_f[i] || seen[i]) continue;
    std::vector<std::size_t> comp{i};
    seen[i] = 1;
    for (std::size_t k = 0; k < comp.size(); ++k) {
      const int x = static_cast<int>(comp[k]) % w, y = static_cast<int>(comp[k]) / w;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const CellIndex n{x + dx, y + dy};
          if (!g.contains(n)) continue;
          const std::size_t ni = g.index(n);
          if (is_f[ni] && !seen[ni]) {
            seen[ni] = 1;
            comp.push_back(ni);
          }
        }
    }
    if (comp.size() < min_cells) continue;
    std::sort(comp.begin(), comp.end());
    out.push_back(comp);
  }
  std::sort(out.begin(), out.end());
  return out;
}
// `rows` at 0.1 m and a frontier detector reserved for that grid, keeping frontiers of one cell
// and more; a test that changes `options` reserves again.
struct DetectorOnRows {
  OccupancyGrid grid;
  FrontierOptions options;
  FrontierDetector detector;
  explicit DetectorOnRows(const std::vector<std::string>& rows) : grid(test::grid_from(rows, 0.1)) {
    options.min_frontier_size_m = 0.1;  // one cell at 0.1 m
    reserve();
  }
  void reserve() { REQUIRE(detector.reserve(options, grid.width(), grid.height())); }
};

}  // namespace

TEST_CASE("frontier: hand-made room, two frontiers, unreachable pocket ignored") {
  const std::vector<std::string> rows = {
      "??????????",  // y = 0
      "?........#",  // y = 1
      "#........#",  // y = 2
      "#........#",  // y = 3
      "##########",  // y = 4
      "#..?######",  // y = 5: a free pocket behind the wall, not reachable
      "##########",  // y = 6
  };
  DetectorOnRows rig(rows);
  auto& [g, o, d] = rig;
  REQUIRE(d.detect(g, {4, 2}) == FrontierStatus::ok);
  // Frontier cells: y = 0, x = 0..9 minus (0,0) and (9,0)? (0,0) has no R neighbour ((0,1) is
  // unknown, (1,0) is unknown), (9,0) has (9,1) = occupied: so x = 1..8 on row 0, plus (0,1).
  // (0,1) is 8-adjacent to (1,0): one frontier of 9 cells.
  REQUIRE(d.frontier_count() == 1);
  const Frontier& f = d.frontier(0);
  CHECK(f.cell_count == 9);
  CHECK(f.size_m == Approx(0.9));
  // Centroid: x mean (1+..+8 + 0)/9 = 36/9 = 4, y mean 1/9; centres at +0.5 cell.
  CHECK(f.centroid.x == Approx(0.45));
  CHECK(f.centroid.y == Approx((1.0 / 9.0 + 0.5) * 0.1));
  // Anchor: the cell nearest the centroid (4, 1/9) is (4,0), on the frontier row.
  CHECK(f.anchor.x == Approx(0.45));
  CHECK(f.anchor.y == Approx(0.05));
  CHECK(f.bfs_distance_cells == 1);  // (4,1) is one step from the robot at (4,2)
  CHECK(f.reached_from == CellIndex{4, 1});
  CHECK(d.frontier_of({3, 0}) == 0);
  CHECK(d.frontier_of({3, 5}) == FrontierDetector::kNoFrontier);
  CHECK_FALSE(d.reachable({1, 5}));
  CHECK(d.reachable({8, 3}));
  CHECK(d.bfs_distance({8, 3}) == 5);

  // Minimum size filter: 1.0 m needs 10 cells, the frontier has 9.
  o.min_frontier_size_m = 1.0;
  rig.reserve();
  REQUIRE(d.detect(g, {4, 2}) == FrontierStatus::ok);
  CHECK(d.frontier_count() == 0);
}

TEST_CASE("frontier: the anchor of a ring round an open space lies on the ring") {
  // A free square seen from inside, unknown all round: one ring frontier whose centroid is the
  // square's middle, 3 cells inside the ring.
  const std::vector<std::string> rows = {
      "?????????", "?????????", "??.....??", "??.....??", "??.....??",
      "??.....??", "??.....??", "?????????", "?????????",
  };
  DetectorOnRows rig(rows);
  auto& [g, o, d] = rig;
  REQUIRE(d.detect(g, {4, 4}) == FrontierStatus::ok);
  REQUIRE(d.frontier_count() == 1);
  const Frontier& f = d.frontier(0);
  // The 7 x 7 border minus its 4 corners (no free 4-neighbour): 20 cells, centroid (4, 4).
  CHECK(f.cell_count == 20);
  CHECK(f.centroid.x == Approx(0.45));
  CHECK(f.centroid.y == Approx(0.45));
  // (4,1), (1,4), (7,4) and (4,7) are 3 cells from the centroid; the smallest index, (4,1), wins.
  CHECK(f.anchor.x == Approx(0.45));
  CHECK(f.anchor.y == Approx(0.15));
  CHECK(d.frontier_of({4, 1}) == 0);
}

TEST_CASE("frontier: start from the nearest free cell when the robot cell is not free") {
  const std::vector<std::string> rows = {
      "?????",
      "#...#",
      "#.#.#",
      "#####",
  };
  DetectorOnRows rig(rows);
  auto& [g, o, d] = rig;
  o.start_search_radius_m = 0.15;  // one cell
  rig.reserve();
  REQUIRE(d.detect(g, {2, 2}) == FrontierStatus::ok);  // (2,2) occupied
  // Candidates at distance 1: (2,1) free (index 7), (1,2) free (11), (3,2) free (13): (2,1).
  CHECK(d.start_cell() == CellIndex{2, 1});
  CHECK(d.frontier_count() == 1);
  // From (2,3): (2,2) is occupied at distance 1, so nothing within one cell... (1,3), (3,3)
  // are walls too: no free start.
  CHECK(d.detect(g, {2, 3}) == FrontierStatus::no_free_start);
  o.start_search_radius_m = 0.0;
  rig.reserve();
  CHECK(d.detect(g, {2, 2}) == FrontierStatus::no_free_start);
  CHECK(d.frontier_count() == 0);
}

TEST_CASE("frontier: capacities are reported") {
  // Four separate frontiers along the top, split by occupied cells.
  const std::vector<std::string> rows = {
      "??#??#??#??",
      "...........",
      "...........",
  };
  DetectorOnRows rig(rows);
  auto& [g, o, d] = rig;
  REQUIRE(d.detect(g, {5, 2}) == FrontierStatus::ok);
  REQUIRE(d.frontier_count() == 4);
  o.max_frontiers = 3;
  rig.reserve();
  CHECK(d.detect(g, {5, 2}) == FrontierStatus::frontier_capacity);
  CHECK(d.frontier_count() == 3);
  o.max_frontiers = 10;
  o.max_frontier_cells = 5;
  rig.reserve();
  CHECK(d.detect(g, {5, 2}) == FrontierStatus::cell_capacity);
  CHECK(d.frontier_count() == 2);
  OccupancyGrid other = test::grid_from({"...", "..."}, 0.1);
  CHECK(d.detect(other, {1, 1}) == FrontierStatus::size_mismatch);
  FrontierDetector unreserved;
  CHECK(unreserved.detect(g, {1, 1}) == FrontierStatus::not_reserved);
  FrontierOptions bad;
  bad.max_frontiers = 0;
  bad.min_frontier_size_m = -1.0;
  test::check_refusal_names(bad.validate(), {"max_frontiers", "min_frontier_size_m"});
}

TEST_CASE("frontier: equals the brute-force definition on random grids, ordered") {
  Random rng(99);
  FrontierDetector d;
  FrontierOptions o;
  o.min_frontier_size_m = 0.3;  // 3 cells at 0.1 m
  REQUIRE(d.reserve(o, 40, 40));
  int with_frontiers = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<std::string> rows(40, std::string(40, '?'));
    const double p_free = rng.uniform(0.3, 0.8), p_occ = rng.uniform(0.0, 0.3);
    for (auto& row : rows)
      for (char& c : row) {
        const double u = rng.uniform();
        c = u < p_free ? '.' : u < p_free + p_occ ? '#' : '?';
      }
    const int rx = static_cast<int>(rng.below(40)), ry = static_cast<int>(rng.below(40));
    rows[static_cast<std::size_t>(ry)][static_cast<std::size_t>(rx)] = '.';
    OccupancyGrid g = test::grid_from(rows, 0.1);
    REQUIRE(d.detect(g, {rx, ry}) == FrontierStatus::ok);
    REQUIRE(test::frontier_groups(d, g) == reference(g, {rx, ry}, 3));
    if (d.frontier_count() > 0) ++with_frontiers;
    for (std::size_t i = 1; i < d.frontier_count(); ++i) {
      const Frontier& a = d.frontier(i - 1);
      const Frontier& b = d.frontier(i);
      REQUIRE(
          (a.bfs_distance_cells < b.bfs_distance_cells ||
           (a.bfs_distance_cells == b.bfs_distance_cells && a.min_cell_index < b.min_cell_index)));
    }
    for (const Frontier& f : d.frontiers()) {
      REQUIRE(d.reachable(f.reached_from));
      REQUIRE(static_cast<std::int32_t>(f.bfs_distance_cells) == d.bfs_distance(f.reached_from));
    }
  }
  CHECK(with_frontiers > 100);
}

TEST_CASE("frontier: a region larger than max_region_cells gives cell_capacity, searched in part") {
  // R is the 8 free cells of the middle row; the unknown row above is one frontier of 8 cells,
  // the one below another.
  const std::vector<std::string> rows = {
      "##########", "#????????#", "#........#", "#????????#", "##########",
  };
  DetectorOnRows rig(rows);
  auto& [g, o, d] = rig;
  o.max_region_cells = 8;
  rig.reserve();
  REQUIRE(d.detect(g, {1, 2}) == FrontierStatus::ok);
  CHECK(d.stats().outer_cells == 8);
  CHECK(d.frontier_count() == 2);
  CHECK(d.frontier(0).cell_count == 8);
  // One cell short: the BFS from (1, 2) holds cells x = 1..7; x = 8 stays out of R, so each
  // frontier is the 7 cells above and below the part searched.
  o.max_region_cells = 7;
  rig.reserve();
  CHECK(d.detect(g, {1, 2}) == FrontierStatus::cell_capacity);
  CHECK(d.stats().outer_cells == 7);
  CHECK_FALSE(d.reachable({8, 2}));
  CHECK(d.reachable({7, 2}));
  REQUIRE(d.frontier_count() == 2);
  CHECK(d.frontier(0).cell_count == 7);
  CHECK(d.frontier(1).cell_count == 7);
  // The outcome is not final: the next update searches again in full, with the same result.
  CHECK(d.update(g, {1, 2}, CellBox{}) == FrontierStatus::cell_capacity);
  CHECK(d.stats().full_detection);
  FrontierOptions bad;
  bad.max_region_cells = 0;
  const Status s = bad.validate();
  REQUIRE_FALSE(s);
  CHECK(s.message().find("max_region_cells") != std::string::npos);
}

TEST_CASE("frontier: the one-byte inner BFS stamps are cleared when the generation wraps") {
  // A detection at generation 1 stamps every frontier cell with 1; after generation 255 the next
  // call clears the stamps and starts again at 1. Without the clearing it would see every cell
  // stamped 1 by the first call as visited and find no frontier.
  Random rng(7);
  std::vector<std::string> rows(30, std::string(30, '?'));
  for (auto& row : rows)
    for (char& c : row) {
      const double u = rng.uniform();
      c = u < 0.6 ? '.' : u < 0.75 ? '#' : '?';
    }
  rows[15][15] = '.';
  OccupancyGrid g = test::grid_from(rows, 0.1);
  FrontierOptions o;
  o.min_frontier_size_m = 0.3;
  FrontierDetector d;
  REQUIRE(d.reserve(o, g.width(), g.height()));
  const Groups expected = reference(g, {15, 15}, 3);
  REQUIRE(expected.size() > 2);
  REQUIRE(d.detect(g, {15, 15}) == FrontierStatus::ok);
  REQUIRE(d.generation() == 1);
  CHECK(test::frontier_groups(d, g) == expected);
  d.set_generation_for_testing(254);
  REQUIRE(d.detect(g, {15, 15}) == FrontierStatus::ok);
  CHECK(d.generation() == 255);
  CHECK(test::frontier_groups(d, g) == expected);
  REQUIRE(d.detect(g, {15, 15}) == FrontierStatus::ok);
  CHECK(d.generation() == 1);
  CHECK(test::frontier_groups(d, g) == expected);
  // The incremental path takes generations too.
  REQUIRE(d.update(g, {15, 15}, CellBox{0, 0, 29, 29}) == FrontierStatus::ok);
  CHECK(d.generation() == 2);
  CHECK(test::frontier_groups(d, g) == expected);
}
