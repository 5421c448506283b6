#pragma once
// Occupancy grids for the mapping and planning tests, fuzzers and benchmark: unknown (placed by
// metres round the start pose, or by cells from a corner), free or drawn from a picture, a fan of
// narrow-FoV beams that maps a hidden world into a grid, and the frontier detector's groups as
// sorted cell indices (the form the tests compare against references). Header-only and without
// Catch, so the fuzzers and benchmarks can use it; a grid that cannot be reserved throws (a test
// fails with the message).
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/mapping/scan.hpp"
#include "algos/planning/costmap.hpp"
#include "algos/planning/frontier_detector.hpp"
#include "hal/support/pose2.hpp"

namespace sae::test {

// A `width` x `height` cell grid at `resolution_m` with its corner at (0, 0), every cell unknown.
inline algos::OccupancyGrid unknown_grid(int width, int height, double resolution_m = 0.05) {
  algos::OccupancyOptions o;
  o.resolution_m = resolution_m;
  algos::OccupancyGrid grid;
  if (!grid.reserve(o, width, height, Point2{0.0, 0.0}))
    throw std::runtime_error("test grid: cannot reserve " + std::to_string(width) + " x " +
                             std::to_string(height) + " cells");
  return grid;
}

// A grid of `width_m` x `height_m` at `resolution_m` centred on the start pose (the origin), every
// cell unknown: the placement OccupancyGrid::reserve(options) gives the engine's map.
inline algos::OccupancyGrid centred_grid(double resolution_m, double width_m, double height_m) {
  algos::OccupancyOptions o;
  o.resolution_m = resolution_m;
  o.width_m = width_m;
  o.height_m = height_m;
  algos::OccupancyGrid grid;
  if (!grid.reserve(o))
    throw std::runtime_error("test grid: cannot reserve " + std::to_string(width_m) + " m x " +
                             std::to_string(height_m) + " m");
  return grid;
}

// The same with every cell free (log-odds -2).
inline algos::OccupancyGrid free_grid(int width, int height, double resolution_m = 0.05) {
  algos::OccupancyGrid grid = unknown_grid(width, height, resolution_m);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) grid.set_log_odds({x, y}, -2.0f);
  return grid;
}

// A grid drawn as rows of text: '#' occupied (+2), '.' free (-2), anything else unknown; row r of
// the picture is y = r.
inline algos::OccupancyGrid grid_from(const std::vector<std::string>& rows, double resolution_m) {
  const int width = static_cast<int>(rows[0].size()), height = static_cast<int>(rows.size());
  algos::OccupancyGrid grid = unknown_grid(width, height, resolution_m);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const char c = rows[static_cast<std::size_t>(y)][static_cast<std::size_t>(x)];
      grid.set_log_odds({x, y}, c == '#' ? 2.0f : c == '.' ? -2.0f : 0.0f);
    }
  return grid;
}

// 4 m x 2 m at 5 cm, all free but a wall across x = 2.0 m (column 40) with a 0.4 m door in
// rows 16-23: the door's centre cells are 0.2 m from the jambs, lethal with a 0.05 m margin on
// the 0.17 m footprint, passable for the footprint alone.
inline algos::OccupancyGrid door_grid() {
  algos::OccupancyGrid grid = unknown_grid(80, 40, algos::OccupancyOptions{}.resolution_m);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 80; ++x)
      grid.set_log_odds({x, y}, x == 40 && (y < 16 || y > 23) ? 2.0f : -2.0f);
  return grid;
}

// The scan of a one-row depth sensor over the sensor's own range, a beam without a return
// clearing nothing: every cell a scan changes is one a beam reached.
inline algos::ScanOptions one_row_scan(const hal::DepthSensorInfo& info) {
  algos::ScanOptions o;
  o.band_rows = 1;
  o.min_range_m = info.min_range_m;
  o.max_range_m = info.max_range_m;
  o.no_return_free_m = 0.0;
  return o;
}

// Reserves `costmap` for `grid` with `options` and builds it whole; true when both succeed.
inline bool build_costmap(algos::Costmap& costmap, const algos::OccupancyGrid& grid,
                          const algos::CostmapOptions& options = algos::CostmapOptions{}) {
  return costmap.reserve(options, grid) &&
         costmap.build(grid) == algos::Costmap::BuildResult::built;
}

// Casts `beams` beams over `fov_rad` around the pose's heading, `range_m` long, into `map`: each
// cell a beam crosses becomes free until it reaches one where `occupied(cell)` holds, which
// becomes occupied and stops it. Returns the box of the cells touched.
template <typename Occupied>
algos::CellBox cast_beams(algos::OccupancyGrid& map, const Occupied& occupied, const Pose2& pose,
                          double fov_rad, double range_m, int beams) {
  algos::CellBox box;
  const double res = map.resolution_m();
  for (int b = 0; b < beams; ++b) {
    const double a = pose.yaw - 0.5 * fov_rad + fov_rad * (b + 0.5) / beams;
    const int steps = static_cast<int>(range_m / (0.5 * res));
    algos::CellIndex last{-1, -1};
    for (int s = 0; s <= steps; ++s) {
      const double r = s * 0.5 * res;
      const algos::CellIndex c = map.cell_at({pose.x + r * std::cos(a), pose.y + r * std::sin(a)});
      if (c == last) continue;
      last = c;
      if (!map.contains(c)) break;
      box.include(c);
      if (occupied(c)) {
        map.set_log_odds(c, 2.0f);
        break;
      }
      map.set_log_odds(c, -2.0f);
    }
  }
  return box;
}

// The detector's frontiers as their cells' grid indices, each frontier sorted, then the list.
using FrontierGroups = std::vector<std::vector<std::size_t>>;
inline FrontierGroups frontier_groups(const algos::FrontierDetector& detector,
                                      const algos::OccupancyGrid& grid) {
  FrontierGroups out;
  for (const algos::Frontier& f : detector.frontiers()) {
    std::vector<std::size_t> cells;
    for (std::size_t k = 0; k < f.cell_count; ++k)
      cells.push_back(grid.index(detector.frontier_cell(f, k)));
    std::sort(cells.begin(), cells.end());
    out.push_back(cells);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace sae::test
