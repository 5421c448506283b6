// The "GRID" section: the occupancy grid's options, geometry and log-odds cells.
#include <cmath>
#include <string>

#include "algos/map_file/sections.hpp"

namespace sae::algos::map_file::detail {

Status write_grid(const algos::OccupancyGrid& grid, ByteWriter& w) {
  if (grid.width() <= 0 || grid.height() <= 0)
    return Status::error("the occupancy grid is not reserved (no cells)");
  const algos::OccupancyOptions& o = grid.options();
  for (double v : {o.resolution_m, o.width_m, o.height_m, o.log_odds_hit, o.log_odds_miss,
                   o.log_odds_min, o.log_odds_max, o.free_threshold, o.occupied_threshold})
    w.f64(v);
  w.u32(static_cast<std::uint32_t>(grid.width()));
  w.u32(static_cast<std::uint32_t>(grid.height()));
  if (!std::isfinite(grid.origin().x) || !std::isfinite(grid.origin().y))
    return Status::error("the occupancy grid origin is not finite");
  w.f64(grid.origin().x);
  w.f64(grid.origin().y);
  for (std::size_t i = 0; i < grid.cell_count(); ++i) {
    const float v = grid.log_odds_at(i);
    if (!std::isfinite(v)) {
      const algos::CellIndex c = grid.cell_of_index(i);
      return Status::error("occupancy grid cell (" + std::to_string(c.x) + ", " +
                           std::to_string(c.y) + ") log odds is not finite");
    }
    w.f32(v);
  }
  return Status::ok();
}

Status read_grid(SectionReader& s, const LoadedMapCapacities& caps, algos::OccupancyGrid& grid) {
  if (s.remaining() < kGridHeaderBytes)
    return s.error("grid header needs " + std::to_string(kGridHeaderBytes) +
                   " bytes, the section holds " + std::to_string(s.remaining()));
  algos::OccupancyOptions o;
  for (double* v : {&o.resolution_m, &o.width_m, &o.height_m, &o.log_odds_hit, &o.log_odds_miss,
                    &o.log_odds_min, &o.log_odds_max, &o.free_threshold, &o.occupied_threshold})
    s.in.f64(*v);
  if (const Status valid = o.validate(); !valid)
    return s.error_at(s.in.offset() - 72, valid.message());
  std::uint32_t width = 0, height = 0;
  Point2 origin;
  const std::size_t size_offset = s.in.offset();
  s.in.u32(width);
  s.in.u32(height);
  s.in.f64(origin.x);
  s.in.f64(origin.y);
  if (width == 0 || height == 0)
    return s.error_at(size_offset, "grid of " + std::to_string(width) + " x " +
                                       std::to_string(height) + " cells has no cells");
  const std::uint64_t cells = std::uint64_t{width} * height;
  if (cells > caps.max_grid_cells)
    return s.error_at(size_offset, std::to_string(cells) + " cells (" + std::to_string(width) +
                                       " x " + std::to_string(height) +
                                       ") exceed the capacity max_grid_cells (" +
                                       std::to_string(caps.max_grid_cells) + ")");
  if (!std::isfinite(origin.x) || !std::isfinite(origin.y))
    return s.error_at(size_offset + 8, "grid origin is not finite");
  if (const Status st = s.expect_remaining(cells * 4, std::to_string(cells) + " cells"); !st)
    return st;
  // Within the reserved capacity (checked above), so the cell storage is reused, not regrown.
  if (const Status st = grid.reserve(o, static_cast<int>(width), static_cast<int>(height), origin);
      !st)
    return s.error_at(size_offset, st.message());
  for (std::size_t i = 0; i < cells; ++i) {
    float v = 0.0f;
    s.in.f32(v);
    const algos::CellIndex c = grid.cell_of_index(i);
    if (!std::isfinite(v))
      return s.error_at(s.in.offset() - 4, "cell (" + std::to_string(c.x) + ", " +
                                               std::to_string(c.y) + ") log odds is not finite");
    grid.set_log_odds(c, v);
  }
  return Status::ok();
}

}  // namespace sae::algos::map_file::detail
