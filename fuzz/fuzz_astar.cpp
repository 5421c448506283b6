// Fuzzes A* and the Dijkstra field on small arbitrary grids. Byte layout: width, height, start x,
// start y, goal x, goal y, gradient/unknown options, then 2 bits per cell (0 unknown, 1 free,
// 2 occupied, 3 free). A returned path must be 8-connected without corner cutting, avoid lethal
// cells (the start may be lethal), join the endpoints, have the reported cost and length, and
// cost exactly the reference Dijkstra optimum. abort() on any violation.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <queue>
#include <utility>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/astar.hpp"
#include "algos/planning/costmap.hpp"
#include "fuzz/fuzz_grid.hpp"

using namespace sae;
using namespace sae::algos;

namespace {
void require(bool condition) {
  if (!condition) std::abort();
}

// Textbook Dijkstra with a binary heap (lazy deletion), written from the cost rules in astar.hpp.
std::vector<std::uint64_t> reference(const Costmap& cm, CellIndex start) {
  const int w = cm.width(), h = cm.height();
  const std::uint64_t inf = ~std::uint64_t{0};
  std::vector<std::uint64_t> dist(static_cast<std::size_t>(w * h), inf);
  using Item = std::pair<std::uint64_t, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  dist[cm.index(start)] = 0;
  open.push({0, cm.index(start)});
  const auto blocked = [&](int x, int y) {
    return x < 0 || y < 0 || x >= w || y >= h || cm.cost({x, y}) == Costmap::kLethal;
  };
  while (!open.empty()) {
    const Item top = open.top();
    open.pop();
    if (top.first != dist[top.second]) continue;
    const int x = static_cast<int>(top.second) % w, y = static_cast<int>(top.second) / w;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if ((dx == 0 && dy == 0) || blocked(x + dx, y + dy)) continue;
        if (dx != 0 && dy != 0 && (blocked(x + dx, y) || blocked(x, y + dy))) continue;
        const std::uint64_t base = (dx != 0 && dy != 0) ? 1414 : 1000;
        const std::uint64_t c = top.first + base * (64 + cm.cost({x + dx, y + dy}));
        const std::size_t ni = static_cast<std::size_t>((y + dy) * w + x + dx);
        if (c < dist[ni]) {
          dist[ni] = c;
          open.push({c, ni});
        }
      }
  }
  return dist;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 8) return 0;
  const int w = 1 + data[0] % 24, h = 1 + data[1] % 24;
  const CellIndex start{data[2] % w, data[3] % h};
  const CellIndex goal{data[4] % w, data[5] % h};
  OccupancyGrid grid = fuzz::grid_from_bits(w, h, data + 8, size - 8, 1u);
  CostmapOptions co;
  co.footprint_radius_m = 0.01 + 0.02 * (data[6] % 8);
  co.inflation_margin_m = 0.0;
  co.gradient_distance_m = 0.05 * (data[6] >> 5);
  co.gradient_max_factor = 0.5 * (data[7] % 8);
  co.unknown_factor = 0.5 * ((data[7] >> 3) % 8);
  co.unknown_traversable = (data[7] & 0x80) == 0;
  Costmap cm;
  if (!cm.reserve(co, grid)) std::abort();
  require(cm.build(grid) == Costmap::BuildResult::built);

  AstarOptions ao;
  ao.max_nodes = 1 + static_cast<std::size_t>(data[6]) * 16;
  GridPlanner planner;
  if (!planner.reserve(ao, cm.cell_count())) std::abort();
  SearchStatus status = planner.begin(cm, start, goal);
  if (cm.lethal(goal)) {
    require(status == SearchStatus::invalid_endpoint);
    return 0;
  }
  require(status == SearchStatus::running);
  while ((status = planner.step(1 + data[5] % 7)) == SearchStatus::running) {
  }
  const std::vector<std::uint64_t> ref = reference(cm, start);
  const std::uint64_t optimum = ref[cm.index(goal)];
  if (status == SearchStatus::no_path) require(optimum == ~std::uint64_t{0});
  if (status != SearchStatus::found) {
    require(status == SearchStatus::no_path || status == SearchStatus::capacity_reached);
    return 0;
  }
  FixedVector<CellIndex> path(static_cast<std::size_t>(w * h));
  require(planner.extract_path(goal, path) == PathResult::ok);
  require(path.size() >= 1 && path[0] == start && path[path.size() - 1] == goal);
  for (std::size_t k = 1; k < path.size(); ++k) {
    const int dx = path[k].x - path[k - 1].x, dy = path[k].y - path[k - 1].y;
    require(dx >= -1 && dx <= 1 && dy >= -1 && dy <= 1 && (dx != 0 || dy != 0));
    require(!cm.lethal(path[k]));
    if (dx != 0 && dy != 0)
      require(!cm.lethal({path[k - 1].x + dx, path[k - 1].y}) &&
              !cm.lethal({path[k - 1].x, path[k - 1].y + dy}));
  }
  const std::uint64_t cost = GridPlanner::path_cost_units(cm, path);
  require(cost == planner.cost_units(goal));
  require(cost == optimum);
  const PathSummary summary = planner.summarize_path(goal);
  require(summary.cell_count == path.size());
  require(summary.cost_units == cost);
  require(GridPlanner::path_length_m(path, 0.05) == summary.length_m);
  // Length is never shorter than the straight line between the endpoints.
  require(summary.length_m + 1e-9 >= distance(grid.center_of(start), grid.center_of(goal)));
  return 0;
}
