// Fuzzes frontier detection (full and incremental) and viewpoint generation on small arbitrary
// grids. Byte layout: width, height, robot x, robot y, min size, change box (4 bytes), change
// value, then 2 bits per cell (0 unknown, 1 free, 2 occupied, 3 free). abort() on any violated
// invariant.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/costmap.hpp"
#include "algos/planning/frontier_detector.hpp"
#include "algos/planning/viewpoint.hpp"
#include "fuzz/fuzz_grid.hpp"
#include "fuzz/fuzz_input.hpp"
#include "tests/test_planning_grids.hpp"

using namespace sae;
using namespace sae::algos;
using sae::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 10) return 0;
  const int w = 2 + data[0] % 31, h = 2 + data[1] % 31;
  const CellIndex robot{data[2] % w, data[3] % h};
  OccupancyGrid grid = fuzz::grid_from_bits(w, h, data + 10, size - 10, 0u);

  FrontierOptions fo;
  fo.min_frontier_size_m = 0.05 * (data[4] % 8);
  fo.max_frontiers = 1 + data[4] % 64;
  FrontierDetector full, incremental;
  if (!full.reserve(fo, w, h) || !incremental.reserve(fo, w, h)) std::abort();
  const FrontierStatus status = full.detect(grid, robot);
  incremental.detect(grid, robot);
  const std::uint32_t min_cells = std::max<std::uint32_t>(
      1, static_cast<std::uint32_t>(std::ceil(fo.min_frontier_size_m / 0.05 - 1e-9)));

  for (const Frontier& f : full.frontiers()) {
    require(f.cell_count >= min_cells);
    require(f.size_m + 1e-9 >= fo.min_frontier_size_m);
    for (std::size_t k = 0; k < f.cell_count; ++k) {
      const CellIndex c = full.frontier_cell(f, k);
      require(grid.state(c) == CellState::unknown);
      bool adjacent = false;
      const CellIndex n4[4] = {{c.x + 1, c.y}, {c.x - 1, c.y}, {c.x, c.y + 1}, {c.x, c.y - 1}};
      for (const CellIndex& n : n4)
        adjacent =
            adjacent || (grid.contains(n) && grid.state(n) == CellState::free && full.reachable(n));
      require(adjacent);
    }
  }
  if (status == FrontierStatus::no_free_start) require(full.frontier_count() == 0);

  Costmap costmap;
  if (!costmap.reserve(CostmapOptions{}, grid)) std::abort();
  require(costmap.build(grid) == Costmap::BuildResult::built);
  ViewpointOptions vo;
  vo.max_candidates_total = 2000;
  ViewpointGenerator generator;
  if (!generator.reserve(vo, fo.max_frontiers, 0.05)) std::abort();
  generator.generate(grid, costmap, full);
  require(generator.viewpoints().size() == full.frontier_count());
  for (const Viewpoint& v : generator.viewpoints()) {
    if (v.status != ViewpointStatus::valid) continue;
    require(grid.contains(v.cell) && grid.state(v.cell) == CellState::free);
    require(full.reachable(v.cell));
    require(!costmap.lethal(v.cell));
    require(std::isfinite(v.pose.yaw) && v.visible_samples >= 1);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const double d = distance(grid.center_of({x, y}), v.pose.position());
        if (grid.state({x, y}) == CellState::occupied) require(d > 0.22);
        if (grid.state({x, y}) == CellState::unknown) require(d > vo.unknown_clearance_m - 1e-9);
      }
    // Outside the grid is unknown too: the clearance disc must fit inside.
    require(v.pose.x - 0.22 > 0.0 && v.pose.y - 0.22 > 0.0);
  }

  // Incremental update after a change of one rectangle must equal a fresh full detection.
  if (status == FrontierStatus::ok && incremental.last_status() == FrontierStatus::ok) {
    const int x0 = data[5] % w, y0 = data[6] % h;
    const int x1 = std::min(w - 1, x0 + data[7] % 8), y1 = std::min(h - 1, y0 + data[8] % 8);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        grid.set_log_odds({x, y}, fuzz::cell_log_odds((data[9] >> ((x + y) % 4 * 2)) & 3u));
    const FrontierStatus si = incremental.update(grid, robot, CellBox{x0, y0, x1, y1});
    const FrontierStatus sf = full.detect(grid, robot);
    require(si == sf);
    if (sf == FrontierStatus::ok)
      require(test::frontier_groups(incremental, grid) == test::frontier_groups(full, grid));
  }
  return 0;
}
