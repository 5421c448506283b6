#pragma once
// The occupancy grids the planning harnesses read from fuzz bytes: 2 bits a cell, row by row,
// lowest bits first. 0 is unknown, 2 occupied, 1 and 3 free (so that random bytes give mostly
// free space, as a mapped home has).
#include <cstddef>
#include <cstdint>

#include "algos/mapping/occupancy_grid.hpp"
#include "fuzz/fuzz_input.hpp"

namespace sae::fuzz {

// The log-odds a 2-bit cell code stands for.
inline float cell_log_odds(unsigned code) { return code == 0 ? 0.0f : code == 2 ? 2.0f : -2.0f; }

// Sets every cell of `grid` from `cells` (`count` bytes); a cell past the end takes the code
// `missing`.
inline void fill_grid_from_bits(algos::OccupancyGrid& grid, const std::uint8_t* cells,
                                std::size_t count, unsigned missing) {
  const int w = grid.width(), h = grid.height();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t bit = static_cast<std::size_t>(y * w + x) * 2;
      const unsigned code = bit / 8 < count ? (cells[bit / 8] >> (bit % 8)) & 3u : missing;
      grid.set_log_odds({x, y}, cell_log_odds(code));
    }
}

// A `w` x `h` grid of 5 cm cells with its corner at (0, 0), every cell unknown.
inline algos::OccupancyGrid unknown_grid(int w, int h) {
  algos::OccupancyOptions o;
  o.resolution_m = 0.05;
  algos::OccupancyGrid grid;
  require(static_cast<bool>(grid.reserve(o, w, h, Point2{0.0, 0.0})));
  return grid;
}

// The same, filled as above.
inline algos::OccupancyGrid grid_from_bits(int w, int h, const std::uint8_t* cells,
                                           std::size_t count, unsigned missing) {
  algos::OccupancyGrid grid = unknown_grid(w, h);
  fill_grid_from_bits(grid, cells, count, missing);
  return grid;
}

}  // namespace sae::fuzz
