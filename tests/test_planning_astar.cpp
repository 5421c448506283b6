#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/astar.hpp"
#include "algos/planning/costmap.hpp"
#include "hal/support/random.hpp"
#include "tests/test_planning_grids.hpp"

using namespace sae;
using namespace sae::algos;

namespace {
// Costmap without inflation: obstacles are lethal cells, nothing else.
CostmapOptions bare_options() {
  CostmapOptions o;
  o.footprint_radius_m = 0.01;
  o.inflation_margin_m = 0.0;
  o.gradient_distance_m = 0.0;
  return o;
}

// A free `width` x `height` grid with a wall in column `wall_x` over rows 0 to `wall_rows` - 1.
OccupancyGrid walled_grid(int width, int height, int wall_x, int wall_rows) {
  OccupancyGrid g = test::free_grid(width, height);
  for (int y = 0; y < wall_rows; ++y) g.set_log_odds({wall_x, y}, 2.0f);
  return g;
}

// Independent reference: textbook O(n^2) Dijkstra written from the cost rules in astar.hpp.
std::vector<std::uint64_t> reference_dijkstra(const Costmap& cm, CellIndex start) {
  const int w = cm.width(), h = cm.height();
  const std::uint64_t inf = ~std::uint64_t{0};
  std::vector<std::uint64_t> dist(static_cast<std::size_t>(w * h), inf);
  std::vector<bool> done(dist.size(), false);
  dist[cm.index(start)] = 0;
  const auto blocked = [&](int x, int y) {
    return x < 0 || y < 0 || x >= w || y >= h || cm.cost({x, y}) == 255;
  };
  for (;;) {
    std::size_t best = dist.size();
    for (std::size_t i = 0; i < dist.size(); ++i)
      if (!done[i] && dist[i] != inf && (best == dist.size() || dist[i] < dist[best])) best = i;
    if (best == dist.size()) break;
    done[best] = true;
    const int x = static_cast<int>(best) % w, y = static_cast<int>(best) / w;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const int nx = x + dx, ny = y + dy;
        if (blocked(nx, ny)) continue;
        if (dx != 0 && dy != 0 && (blocked(x + dx, y) || blocked(x, y + dy))) continue;
        const std::uint64_t base = (dx != 0 && dy != 0) ? 1414 : 1000;
        const std::uint64_t c = dist[best] + base * (64 + cm.cost({nx, ny}));
        const std::size_t ni = static_cast<std::size_t>(ny * w + nx);
        if (c < dist[ni]) dist[ni] = c;
      }
  }
  return dist;
}
}  // namespace

TEST_CASE("astar: straight corridor, cost and length by hand") {
  OccupancyGrid g = test::free_grid(12, 3);
  Costmap cm;
  REQUIRE(test::build_costmap(cm, g, bare_options()));
  GridPlanner p;
  REQUIRE(p.reserve(AstarOptions{}, cm.cell_count()));
  REQUIRE(p.begin(cm, {1, 1}, {11, 1}) == SearchStatus::running);
  REQUIRE(p.step(1000) == SearchStatus::found);
  const PathSummary s = p.summarize_path({11, 1});
  CHECK(s.cell_count == 11);
  CHECK(s.length_m == Approx(0.5));
  CHECK(s.cost_units == 10u * 1000u * 64u);
  CHECK(p.cost_units_to_m(s.cost_units) == Approx(0.5));
  FixedVector<CellIndex> path(64);
  REQUIRE(p.extract_path({11, 1}, path) == PathResult::ok);
  REQUIRE(path.size() == 11);
  CHECK(path[0] == CellIndex{1, 1});
  CHECK(path[10] == CellIndex{11, 1});
  FixedVector<CellIndex> tiny(3);
  CHECK(p.extract_path({11, 1}, tiny) == PathResult::capacity);
}

TEST_CASE("astar: no corner cutting between diagonal obstacles") {
  // . #
  // # .   from (0,1) to (1,0) the only diagonal squeezes between two lethal cells.
  OccupancyGrid g = test::free_grid(2, 2);
  g.set_log_odds({1, 1}, 2.0f);
  g.set_log_odds({0, 0}, 2.0f);
  Costmap cm;
  REQUIRE(test::build_costmap(cm, g, bare_options()));
  CHECK(GridPlanner::step_cost_units(cm, {0, 1}, {1, 0}) == GridPlanner::kNoStep);
  GridPlanner p;
  REQUIRE(p.reserve(AstarOptions{}, cm.cell_count()));
  REQUIRE(p.begin(cm, {0, 1}, {1, 0}) == SearchStatus::running);
  CHECK(p.step(100) == SearchStatus::no_path);
}

TEST_CASE("astar: invalid endpoints and capacity are distinct outcomes") {
  OccupancyGrid g = walled_grid(30, 30, 15, 25);
  Costmap cm;
  REQUIRE(test::build_costmap(cm, g, bare_options()));
  GridPlanner p;
  AstarOptions o;
  o.max_nodes = 20;
  REQUIRE(p.reserve(o, cm.cell_count()));
  CHECK(p.begin(cm, {1, 1}, {15, 3}) == SearchStatus::invalid_endpoint);  // goal lethal
  CHECK(p.begin(cm, {-1, 1}, {3, 3}) == SearchStatus::invalid_endpoint);
  REQUIRE(p.begin(cm, {1, 1}, {28, 1}) == SearchStatus::running);
  CHECK(p.step(100000) == SearchStatus::capacity_reached);
  CHECK(p.open_entries() <= 20);
  o.max_nodes = 100000;
  REQUIRE(p.reserve(o, cm.cell_count()));
  REQUIRE(p.begin(cm, {1, 1}, {28, 1}) == SearchStatus::running);
  CHECK(p.step(100000) == SearchStatus::found);
  // Lethal start allowed by default, refused when disabled.
  CHECK(p.begin(cm, {15, 3}, {28, 1}) == SearchStatus::running);
  o.allow_lethal_start = false;
  REQUIRE(p.reserve(o, cm.cell_count()));
  CHECK(p.begin(cm, {15, 3}, {28, 1}) == SearchStatus::invalid_endpoint);
  AstarOptions bad;
  bad.max_nodes = 0;
  CHECK_FALSE(bad.validate());
}

TEST_CASE("astar and distance field are optimal against a plain Dijkstra on random grids") {
  Random rng(20261212);
  GridPlanner astar, field;
  REQUIRE(astar.reserve(AstarOptions{}, 24 * 24));
  REQUIRE(field.reserve(AstarOptions{}, 24 * 24));
  int found = 0, no_path = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int w = 3 + static_cast<int>(rng.below(22));
    const int h = 3 + static_cast<int>(rng.below(22));
    OccupancyGrid g = test::free_grid(w, h);
    const double density = rng.uniform(0.0, 0.4);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        if (rng.bernoulli(density))
          g.set_log_odds({x, y}, 2.0f);
        else if (rng.bernoulli(0.25))
          g.set_log_odds({x, y}, 0.0f);
      }
    CostmapOptions co;
    co.footprint_radius_m = 0.01;
    co.inflation_margin_m = 0.0;
    co.gradient_distance_m = rng.uniform(0.0, 0.2);
    co.gradient_max_factor = rng.uniform(0.0, 3.0);
    co.unknown_factor = rng.uniform(0.0, 3.0);
    Costmap cm;
    REQUIRE(test::build_costmap(cm, g, co));
    const CellIndex s{static_cast<int>(rng.below(static_cast<std::uint64_t>(w))),
                      static_cast<int>(rng.below(static_cast<std::uint64_t>(h)))};
    const CellIndex t{static_cast<int>(rng.below(static_cast<std::uint64_t>(w))),
                      static_cast<int>(rng.below(static_cast<std::uint64_t>(h)))};
    const std::vector<std::uint64_t> ref = reference_dijkstra(cm, s);
    REQUIRE(field.begin_distance_field(cm, s) == SearchStatus::running);
    // Sliced one expansion at a time: slicing must not change the result.
    std::size_t guard = 0;
    while (field.step(1) == SearchStatus::running) REQUIRE(++guard < 10000);
    REQUIRE(field.status() == SearchStatus::found);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const std::uint64_t r = ref[cm.index({x, y})];
        if (r == ~std::uint64_t{0})
          REQUIRE_FALSE(field.settled({x, y}));
        else
          REQUIRE(field.cost_units({x, y}) == r);
      }
    if (cm.lethal(t)) {
      CHECK(astar.begin(cm, s, t) == SearchStatus::invalid_endpoint);
      continue;
    }
    REQUIRE(astar.begin(cm, s, t) == SearchStatus::running);
    const SearchStatus st = astar.step(100000);
    const std::uint64_t r = ref[cm.index(t)];
    if (r == ~std::uint64_t{0}) {
      REQUIRE(st == SearchStatus::no_path);
      ++no_path;
      continue;
    }
    REQUIRE(st == SearchStatus::found);
    ++found;
    REQUIRE(astar.cost_units(t) == r);
    FixedVector<CellIndex> path(1024);
    REQUIRE(astar.extract_path(t, path) == PathResult::ok);
    CHECK(path[0] == s);
    CHECK(path[path.size() - 1] == t);
    CHECK(GridPlanner::path_cost_units(cm, path) == r);
    CHECK(GridPlanner::path_length_m(path, 0.05) == astar.summarize_path(t).length_m);
  }
  CHECK(found > 100);
  CHECK(no_path > 10);
}

TEST_CASE("astar: max_nodes counts open cells; each cell is in the open list at most once") {
  // A distance field from the centre of an open n x n grid (no inflation, no penalties): the open
  // list peaks when the wavefront is the outer ring, 4 (n - 1) cells (worked out by hand: every
  // ring-k cell is first reached from ring k - 1 with its final cost, so no cell is open twice).
  for (int n : {5, 9, 11}) {
    OccupancyGrid g = test::free_grid(n, n);
    Costmap cm;
    REQUIRE(test::build_costmap(cm, g, bare_options()));
    const std::size_t ring = static_cast<std::size_t>(4 * (n - 1));
    for (std::size_t capacity : {ring - 1, ring}) {
      AstarOptions o;
      o.max_nodes = capacity;
      GridPlanner p;
      REQUIRE(p.reserve(o, cm.cell_count()));
      SearchStatus s = p.begin_distance_field(cm, {n / 2, n / 2});
      while (s == SearchStatus::running) s = p.step(7);
      INFO("n = " << n << ", max_nodes = " << capacity);
      CHECK(s == (capacity == ring ? SearchStatus::found : SearchStatus::capacity_reached));
    }
  }
  // With cost gradients a cell is often reached again on a cheaper path; its key is decreased in
  // place, so the open list never holds more entries than there are unsettled traversable cells.
  Random rng(3);
  for (int trial = 0; trial < 30; ++trial) {
    const int w = 12, h = 10;
    OccupancyGrid g = test::free_grid(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (rng.uniform(0.0, 1.0) < 0.12) g.set_log_odds({x, y}, 3.0f);
    CostmapOptions co = bare_options();
    co.gradient_distance_m = 0.15;
    Costmap cm;
    REQUIRE(test::build_costmap(cm, g, co));
    GridPlanner p;
    REQUIRE(p.reserve(AstarOptions{}, cm.cell_count()));
    const CellIndex start{static_cast<int>(rng.uniform(0.0, w)),
                          static_cast<int>(rng.uniform(0.0, h))};
    SearchStatus s = p.begin_distance_field(cm, start);
    while (s == SearchStatus::running) {
      s = p.step(1);
      std::size_t unsettled = 0;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) unsettled += !p.settled({x, y}) && !cm.lethal({x, y});
      REQUIRE(p.open_entries() <= unsettled);
    }
    CHECK(s == SearchStatus::found);
  }
}

TEST_CASE("astar: the search stamps restart before they wrap and old marks never read as current") {
  // A wall splits the grid: a search on the left settles only left cells. Searches on the right
  // then must not see the left cells as settled, also across the restart of the stamps (the
  // stamp and the step direction share one 32-bit word; without the restart the stamp of the
  // search after the last one would alias the untouched mark 0).
  OccupancyGrid g = walled_grid(9, 5, 4, 5);
  Costmap cm;
  REQUIRE(test::build_costmap(cm, g, bare_options()));
  GridPlanner p;
  REQUIRE(p.reserve(AstarOptions{}, cm.cell_count()));
  const auto run_field = [&](CellIndex start) {
    SearchStatus s = p.begin_distance_field(cm, start);
    while (s == SearchStatus::running) s = p.step(1000);
    REQUIRE(s == SearchStatus::found);
  };
  const auto settled_count = [&](int x_begin, int x_end) {
    int n = 0;
    for (int y = 0; y < 5; ++y)
      for (int x = x_begin; x < x_end; ++x) n += p.settled({x, y}) ? 1 : 0;
    return n;
  };
  run_field({1, 2});
  CHECK(settled_count(0, 4) == 20);
  CHECK(settled_count(4, 9) == 0);
  // The last search of an epoch uses the largest stamps the record holds.
  p.set_search_id_for_testing(GridPlanner::kSearchesPerStampEpoch - 1);
  run_field({1, 2});
  CHECK(p.search_id() == GridPlanner::kSearchesPerStampEpoch);
  CHECK(settled_count(0, 4) == 20);
  CHECK(p.cost_units({3, 2}) == 2u * 1000u * 64u);
  // The next search restarts the stamps: the left cells closed with the largest stamp are not
  // settled in it, and its costs are those of a fresh planner.
  run_field({7, 2});
  CHECK(p.search_id() == 1u);
  CHECK(settled_count(0, 4) == 0);
  CHECK(settled_count(5, 9) == 20);
  CHECK(p.cost_units({5, 0}) == 2u * 1414u * 64u);
  REQUIRE(p.begin(cm, {8, 4}, {5, 0}) == SearchStatus::running);
  CHECK(p.step(1000) == SearchStatus::found);
  CHECK(p.cost_units({5, 0}) == (3u * 1414u + 1000u) * 64u);
  CHECK_FALSE(p.settled({1, 2}));
}

TEST_CASE("astar: a cost beyond the 32-bit closed record stops the search with capacity_reached") {
  // One row of unknown cells at the largest unknown factor: a straight step costs
  // 1000 * (64 + 250) = 314 000 units, so 13 678 steps stay within 2^32 - 1 and 13 679 do not.
  const int n = 13700;
  OccupancyGrid g = test::free_grid(n, 1);
  for (int x = 0; x < n; ++x) g.set_log_odds({x, 0}, 0.0f);
  CostmapOptions co = bare_options();
  co.unknown_factor = 3.9;
  Costmap cm;
  REQUIRE(test::build_costmap(cm, g, co));
  REQUIRE(cm.cost({1, 0}) == 250);
  GridPlanner p;
  REQUIRE(p.reserve(AstarOptions{}, cm.cell_count()));
  const std::uint64_t step = 1000u * (64u + 250u);
  REQUIRE(step * 13678u <= 0xFFFFFFFFull);
  REQUIRE(step * 13679u > 0xFFFFFFFFull);
  REQUIRE(p.begin(cm, {0, 0}, {13678, 0}) == SearchStatus::running);
  CHECK(p.step(100000) == SearchStatus::found);
  CHECK(p.cost_units({13678, 0}) == step * 13678u);
  CHECK(p.summarize_path({13678, 0}).cell_count == 13679u);
  REQUIRE(p.begin(cm, {0, 0}, {13679, 0}) == SearchStatus::running);
  CHECK(p.step(100000) == SearchStatus::capacity_reached);
  CHECK_FALSE(p.settled({13679, 0}));
  CHECK(p.settled({13678, 0}));
}
