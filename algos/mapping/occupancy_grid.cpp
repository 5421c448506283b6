#include "algos/mapping/occupancy_grid.hpp"

#include <algorithm>
#include <cmath>

#include "hal/support/declared_ranges.hpp"

namespace sae::algos {

Status OccupancyOptions::validate() const {
  ValidationReport report("occupancy grid");
  check_declared_ranges(*this, report, "");
  report.require(free_threshold < 0.0 && free_threshold > log_odds_min,
                 "free_threshold must lie in (log_odds_min, 0)");
  report.require(occupied_threshold > 0.0 && occupied_threshold < log_odds_max,
                 "occupied_threshold must lie in (0, log_odds_max)");
  report.require(
      log_odds_miss < free_threshold,
      "log_odds_miss must be below free_threshold so that one clear pass marks a cell free");
  return report.status();
}

std::size_t OccupancyGrid::bytes_required(const OccupancyOptions& options) {
  const auto w = static_cast<std::size_t>(std::ceil(options.width_m / options.resolution_m));
  const auto h = static_cast<std::size_t>(std::ceil(options.height_m / options.resolution_m));
  return w * h * sizeof(float);
}

Status OccupancyGrid::reserve(const OccupancyOptions& options) {
  const Status valid = options.validate();
  if (!valid) return valid;
  const int w = static_cast<int>(std::ceil(options.width_m / options.resolution_m));
  const int h = static_cast<int>(std::ceil(options.height_m / options.resolution_m));
  // The start pose (map origin) sits at the centre of the grid.
  return reserve(options, w, h,
                 Point2{-0.5 * w * options.resolution_m, -0.5 * h * options.resolution_m});
}

Status OccupancyGrid::reserve(const OccupancyOptions& options, int width_cells, int height_cells,
                              Point2 origin) {
  const Status valid = options.validate();
  if (!valid) return valid;
  if (width_cells <= 0 || height_cells <= 0)
    return Status::error("occupancy grid: width and height must be positive cell counts");
  options_ = options;
  width_ = width_cells;
  height_ = height_cells;
  resolution_m_ = options.resolution_m;
  origin_ = origin;
  free_threshold_ = static_cast<float>(options.free_threshold);
  occupied_threshold_ = static_cast<float>(options.occupied_threshold);
  log_odds_min_ = static_cast<float>(options.log_odds_min);
  log_odds_max_ = static_cast<float>(options.log_odds_max);
  cells_.assign(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_), 0.0f);
  dirty_ = CellBox{};
  return Status::ok();
}

void OccupancyGrid::clear() {
  std::fill(cells_.begin(), cells_.end(), 0.0f);
  mark_all_dirty();
}

void OccupancyGrid::mark_dirty(CellIndex a, CellIndex b) {
  const int lo_x = std::max(0, std::min(a.x, b.x)), hi_x = std::min(width_ - 1, std::max(a.x, b.x));
  const int lo_y = std::max(0, std::min(a.y, b.y)),
            hi_y = std::min(height_ - 1, std::max(a.y, b.y));
  if (hi_x < lo_x || hi_y < lo_y) return;
  if (dirty_.empty()) {
    dirty_ = {lo_x, lo_y, hi_x, hi_y};
    return;
  }
  dirty_.min_x = std::min(dirty_.min_x, lo_x);
  dirty_.min_y = std::min(dirty_.min_y, lo_y);
  dirty_.max_x = std::max(dirty_.max_x, hi_x);
  dirty_.max_y = std::max(dirty_.max_y, hi_y);
}

void OccupancyGrid::copy_cells_from(const OccupancyGrid& other, const CellBox& box) {
  const int lo_x = std::max(0, box.min_x), hi_x = std::min(width_ - 1, box.max_x);
  const int lo_y = std::max(0, box.min_y), hi_y = std::min(height_ - 1, box.max_y);
  if (hi_x < lo_x || hi_y < lo_y) return;
  for (int y = lo_y; y <= hi_y; ++y) {
    const std::size_t first = index({lo_x, y});
    std::copy(other.cells_.begin() + static_cast<std::ptrdiff_t>(first),
              other.cells_.begin() +
                  static_cast<std::ptrdiff_t>(first + static_cast<std::size_t>(hi_x - lo_x + 1)),
              cells_.begin() + static_cast<std::ptrdiff_t>(first));
  }
}

void OccupancyGrid::copy_cells_from(const OccupancyGrid& other) {
  std::copy(other.cells_.begin(), other.cells_.end(), cells_.begin());
}

void OccupancyOptions::declare_settings(SettingsScope scope) {
  scope.real("resolution_m", resolution_m, "m", {0.005, 1.0});
  scope.real("width_m", width_m, "m", {1.0, 500.0});
  scope.real("height_m", height_m, "m", {1.0, 500.0});
  scope.real("log_odds_hit", log_odds_hit, "log-odds", {0.01, 10.0});
  scope.real("log_odds_miss", log_odds_miss, "log-odds", {-10.0, -0.01});
  scope.real("log_odds_min", log_odds_min, "log-odds", {-50.0, -0.01});
  scope.real("log_odds_max", log_odds_max, "log-odds", {0.01, 50.0});
  scope.real("free_threshold", free_threshold, "log-odds");          // (log_odds_min, 0)
  scope.real("occupied_threshold", occupied_threshold, "log-odds");  // (0, log_odds_max)
}

}  // namespace sae::algos
