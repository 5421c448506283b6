#include "algos/mapping/scan.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "algos/mapping/grid_line.hpp"
#include "hal/support/declared_ranges.hpp"
#include "hal/support/deterministic_math.hpp"

namespace sae::algos {

Status ScanOptions::validate() const {
  ValidationReport report("scan");
  constexpr auto whole = ValidationReport::Numbers::whole;  // counts
  check_declared_ranges(*this, report, "");
  report.require_range("band_rows", band_rows, 1, 64, "", whole);
  report.require(min_range_m < max_range_m, "min_range_m must be below max_range_m");
  report.require_range("no_return_free_m", no_return_free_m, 0.0, 30.0, "m");
  report.require_range("no_return_neighbours", no_return_neighbours, 0, 64, "beams", whole);
  return report.status();
}

Status ScanGeometry::configure(const hal::DepthSensorInfo& sensor, const ScanOptions& options) {
  const Status valid = options.validate();
  if (!valid) return valid;
  const auto& k = sensor.intrinsics;
  if (k.width_px <= 0 || k.height_px <= 0 || !(k.fx_px > 0.0))
    return Status::error(
        "scan: depth sensor intrinsics invalid (width, height and fx must be > 0)");
  // A NaN principal point would reach an int cast in extract() (undefined behaviour; found by
  // fuzz_scan_odometry), a NaN mount every scan endpoint.
  if (!std::isfinite(k.fx_px) || !std::isfinite(k.cx_px) || !std::isfinite(k.cy_px))
    return Status::error("scan: depth sensor intrinsics invalid (fx, cx and cy must be finite)");
  if (!std::isfinite(sensor.mount.x) || !std::isfinite(sensor.mount.y) ||
      !std::isfinite(sensor.mount.yaw))
    return Status::error("scan: depth sensor mount pose is not finite");
  options_ = options;
  options_.min_range_m = std::max(options.min_range_m, sensor.min_range_m);
  options_.max_range_m = std::min(options.max_range_m, sensor.max_range_m);
  intrinsics_ = k;
  mount_ = sensor.mount;
  const auto beams = static_cast<std::size_t>(k.width_px);
  bearing_rad_.reserve_capacity(beams);
  inverse_cos_.reserve_capacity(beams);
  for (int u = 0; u < k.width_px; ++u) {
    // Image columns grow to the right, which is -y in the sensor frame.
    const double bearing = sae::atan2(k.cx_px - (u + 0.5), k.fx_px);
    bearing_rad_.push_back(bearing);
    inverse_cos_.push_back(1.0 / sae::cos(bearing));
  }
  return Status::ok();
}

Status ScanExtractor::reserve(const ScanGeometry& geometry) {
  column_values_.reserve_capacity(static_cast<std::size_t>(geometry.options().band_rows));
  return Status::ok();
}

std::size_t ScanExtractor::extract(const ScanGeometry& geometry, const hal::DepthFrame& frame,
                                   float* ranges_m) {
  const std::size_t beams = geometry.beam_count();
  std::size_t valid = 0;
  if (frame.width_px != static_cast<int>(beams) || frame.height_px <= 0) {
    for (std::size_t b = 0; b < beams; ++b) ranges_m[b] = 0.0f;
    return 0;
  }
  const int band = std::min(geometry.options().band_rows, frame.height_px);
  // Clamped as a double: the cast of a cy beyond the int range is undefined behaviour (a finite
  // cy of -6.7e106, fuzz_scan_odometry); the same row as clamping after the cast otherwise.
  const int centre = static_cast<int>(
      std::clamp(geometry.intrinsics().cy_px, 0.0, static_cast<double>(frame.height_px - 1)));
  int first_row = std::clamp(centre - band / 2, 0, frame.height_px - band);
  const double min_r = geometry.options().min_range_m;
  const double max_r = geometry.options().max_range_m;
  for (std::size_t b = 0; b < beams; ++b) {
    column_values_.clear();
    for (int row = first_row; row < first_row + band; ++row) {
      const float z = frame.at(row, static_cast<int>(b));
      if (std::isfinite(z) && z > 0.0f) column_values_.push_back(z);
    }
    float range = 0.0f;
    // A beam needs a majority of valid pixels in its band; the median rejects single outliers.
    if (column_values_.size() * 2 > static_cast<std::size_t>(band)) {
      auto mid = column_values_.begin() + static_cast<std::ptrdiff_t>(column_values_.size() / 2);
      std::nth_element(column_values_.begin(), mid, column_values_.end());
      const double r = static_cast<double>(*mid) * geometry.inverse_cos_[b];
      if (r >= min_r && r <= max_r) {
        range = static_cast<float>(r);
        ++valid;
      }
    }
    ranges_m[b] = range;
  }
  return valid;
}

std::size_t integrate_scan_work_bound(const ScanGeometry& geometry, double resolution_m) {
  const double longest_m =
      std::max(geometry.options().max_range_m, geometry.options().no_return_free_m);
  // Bresenham visits max(|dx|, |dy|) cells before the end cell; each of |dx| and |dy| is at most
  // longest_m / resolution_m + 1 once both ends are quantised to cells; then the end cell itself.
  const auto steps = static_cast<std::size_t>(std::ceil(longest_m / resolution_m)) + 2;
  return geometry.beam_count() * (steps + 1);
}

std::size_t integrate_scan(OccupancyGrid& grid, const ScanGeometry& geometry,
                           const Pose2& base_pose, const float* ranges_m) {
  const Pose2 sensor = base_pose.compose(geometry.mount());
  const CellIndex start = grid.cell_at(sensor.position());
  const float miss = static_cast<float>(grid.options().log_odds_miss);
  const float hit = static_cast<float>(grid.options().log_odds_hit);
  std::size_t updated = 0;
  const std::size_t beams = geometry.beam_count();
  const double no_return_free_m = geometry.options().no_return_free_m;
  const auto window = static_cast<std::size_t>(geometry.options().no_return_neighbours);
  for (std::size_t b = 0; b < beams; ++b) {
    double range = ranges_m[b];
    bool hit_at_end = true;
    if (!(range > 0.0)) {
      if (!(no_return_free_m > 0.0)) continue;
      // Free only up to where the neighbours see the first obstacle.
      range = no_return_free_m;
      const std::size_t lo = b >= window ? b - window : 0;
      const std::size_t hi = std::min(beams - 1, b + window);
      for (std::size_t n = lo; n <= hi; ++n)
        if (ranges_m[n] > 0.0f)
          range = std::min(range, static_cast<double>(ranges_m[n]) - grid.resolution_m());
      if (range <= grid.resolution_m()) continue;
      hit_at_end = false;
    }
    const double angle = sensor.yaw + geometry.bearing_rad(b);
    const CosSin direction = cos_sin(angle);
    const Point2 end_point{sensor.x + range * direction.cos, sensor.y + range * direction.sin};
    const CellIndex end = grid.cell_at(end_point);
    grid.mark_dirty(start, end);
    // Bresenham from the sensor cell to the end cell; every cell before the end is a miss.
    GridLine line(start, end);
    bool stopped = false;
    while (!line.at_end()) {
      const CellIndex c = line.cell();
      if (!grid.contains(c)) break;
      // A zero reading is also what the sensor gives for a surface nearer than its minimum range,
      // so a no-return beam must never erase an obstacle the map already holds: it stops at the
      // first cell with net hit evidence. Only a real return can clear such a cell.
      if (!hit_at_end && grid.log_odds_at(grid.index(c)) > 0.0f) {
        stopped = true;
        break;
      }
      grid.add_log_odds(grid.index(c), miss);
      ++updated;
      line.step();
    }
    if (!stopped && line.at_end() && grid.contains(end) &&
        (hit_at_end || grid.log_odds_at(grid.index(end)) <= 0.0f)) {
      grid.add_log_odds(grid.index(end), hit_at_end ? hit : miss);
      ++updated;
    }
  }
  return updated;
}

void ScanOptions::declare_settings(SettingsScope scope) {
  scope.real("min_range_m", min_range_m, "m", {0.0, 10.0});
  scope.real("max_range_m", max_range_m, "m", {0.1, 30.0});
}

}  // namespace sae::algos
