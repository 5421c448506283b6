#include "algos/planning/costmap.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sae::algos {

Status CostmapOptions::validate() const {
  ValidationReport report("costmap");
  report.require_range("footprint_radius_m", footprint_radius_m, 0.01, 2.0, "m");
  report.require_range("inflation_margin_m", inflation_margin_m, 0.0, 1.0, "m");
  report.require_range("gradient_distance_m", gradient_distance_m, 0.0, 5.0, "m");
  report.require_range("gradient_max_factor", gradient_max_factor, 0.0, 3.9, "(cost factor)");
  report.require_range("unknown_factor", unknown_factor, 0.0, 3.9, "(cost factor)");
  return report.status();
}

namespace {
// Distance in cells at which the transform saturates: every cell farther than this from an
// obstacle has no penalty, so larger distances are never needed.
std::int64_t saturation_cells(const CostmapOptions& options, double resolution_m) {
  const double band_m =
      options.footprint_radius_m + options.inflation_margin_m + options.gradient_distance_m;
  return static_cast<std::int64_t>(std::ceil(band_m / resolution_m)) + 1;
}
// Lower envelope of the parabolas (q - i)^2 + f[i] over one line (Felzenszwalb & Huttenlocher):
// out[q] = min_i (q - i)^2 + f[i], saturated. Breakpoints come from exact integer numerators, so
// the squared distances are exact below the saturation.
void lower_envelope(const std::int64_t* f, std::size_t n, std::int64_t sat, std::int32_t* v,
                    double* z, std::int64_t* out) {
  const double infinity = 1e300;
  std::size_t k = 0;
  v[0] = 0;
  z[0] = -infinity;
  z[1] = infinity;
  for (std::size_t q = 1; q < n; ++q) {
    const std::int64_t qi = static_cast<std::int64_t>(q);
    // z[0] = -infinity stops the loop at k = 0.
    const auto intersect = [&](std::int64_t vk) {
      return static_cast<double>((f[q] + qi * qi) - (f[vk] + vk * vk)) /
             static_cast<double>(2 * (qi - vk));
    };
    double s = intersect(v[k]);
    while (s <= z[k]) {
      --k;
      s = intersect(v[k]);
    }
    ++k;
    v[k] = static_cast<std::int32_t>(q);
    z[k] = s;
    z[k + 1] = infinity;
  }
  k = 0;
  for (std::size_t q = 0; q < n; ++q) {
    const double qd = static_cast<double>(q);
    while (z[k + 1] < qd) ++k;
    const std::int64_t dq = static_cast<std::int64_t>(q) - v[k];
    out[q] = std::min(sat, dq * dq + f[v[k]]);
  }
}

std::uint8_t penalty_from_factor(double factor) {
  const double p = std::round(factor * static_cast<double>(Costmap::kPenaltyScale));
  return static_cast<std::uint8_t>(std::min(p, static_cast<double>(Costmap::kMaxPenalty)));
}
}  // namespace

std::size_t Costmap::bytes_required(const CostmapOptions& options, int width_cells,
                                    int height_cells, double resolution_m) {
  if (width_cells <= 0 || height_cells <= 0 || !(resolution_m > 0.0)) return 0;
  const std::size_t cells =
      static_cast<std::size_t>(width_cells) * static_cast<std::size_t>(height_cells);
  const std::size_t line = static_cast<std::size_t>(std::max(width_cells, height_cells)) + 1;
  const std::int64_t sat = saturation_cells(options, resolution_m);
  const std::size_t table = static_cast<std::size_t>(sat * sat) + 1;
  return cells * (sizeof(std::uint8_t) + 2 * sizeof(std::uint16_t)) + table +
         line * (2 * sizeof(std::int64_t) + sizeof(std::int32_t) + sizeof(double)) + sizeof(double);
}

Status Costmap::reserve(const CostmapOptions& options, const OccupancyGrid& grid) {
  return reserve(options, grid.width(), grid.height(), grid.resolution_m());
}

Status Costmap::reserve(const CostmapOptions& options, int width_cells, int height_cells,
                        double resolution_m) {
  const Status valid = options.validate();
  if (!valid) return valid;
  if (width_cells <= 0 || height_cells <= 0)
    return Status::error("costmap: width and height must be positive cell counts (got " +
                         std::to_string(width_cells) + " x " + std::to_string(height_cells) + ")");
  if (!(resolution_m > 0.0) || !std::isfinite(resolution_m))
    return Status::error("costmap: resolution_m must be > 0");
  // Distances are kept per cell in 16 bits (squared, saturated): enough for a band of 255 cells.
  const std::int64_t sat = saturation_cells(options, resolution_m);
  if (sat * sat > kMaxSquaredDistance)
    return Status::error(
        "costmap: the distance band (footprint_radius_m + inflation_margin_m + "
        "gradient_distance_m) is " +
        std::to_string(sat) + " cells at a resolution of " + std::to_string(resolution_m) +
        " m; at most 255 cells are supported");
  options_ = options;
  width_ = width_cells;
  height_ = height_cells;
  resolution_m_ = resolution_m;
  built_ = false;
  const std::size_t cells =
      static_cast<std::size_t>(width_cells) * static_cast<std::size_t>(height_cells);
  cost_.assign(cells, kLethal);
  squared_distance_.assign(cells, 0);
  column_distance_.assign(cells, 0);
  const std::size_t line = static_cast<std::size_t>(std::max(width_cells, height_cells)) + 1;
  line_values_.assign(line, 0);
  line_output_.assign(line, 0);
  envelope_vertex_.assign(line, 0);
  envelope_boundary_.assign(line + 1, 0.0);

  reserved_margin_m_ = options.inflation_margin_m;
  penalty_by_squared_distance_.reserve(static_cast<std::size_t>(
      saturation_cells(options, resolution_m) * saturation_cells(options, resolution_m) + 1));
  compute_penalties();
  return Status::ok();
}

void Costmap::compute_penalties() {
  const std::int64_t sat = saturation_cells(options_, resolution_m_);
  saturation_squared_cells_ = sat * sat;
  // Never above the size reserved at start-up (a smaller margin needs a smaller table).
  penalty_by_squared_distance_.assign(static_cast<std::size_t>(saturation_squared_cells_) + 1, 0);
  const double lethal_m = lethal_radius_m();
  const double max_penalty = std::round(options_.gradient_max_factor * kPenaltyScale);
  for (std::int64_t d2 = 0; d2 <= saturation_squared_cells_; ++d2) {
    const double d_m = std::sqrt(static_cast<double>(d2)) * resolution_m_;
    std::uint8_t p = 0;
    if (d_m <= lethal_m) {
      p = kLethal;
    } else if (options_.gradient_distance_m > 0.0 &&
               d_m < lethal_m + options_.gradient_distance_m) {
      const double fraction = 1.0 - (d_m - lethal_m) / options_.gradient_distance_m;
      p = static_cast<std::uint8_t>(
          std::min(std::round(max_penalty * fraction), static_cast<double>(kMaxPenalty)));
    }
    penalty_by_squared_distance_[static_cast<std::size_t>(d2)] = p;
  }
}

bool Costmap::set_inflation_margin_m(double margin_m) {
  if (cost_.empty() || !(margin_m >= 0.0) || margin_m > reserved_margin_m_) return false;
  if (margin_m == options_.inflation_margin_m) return true;
  options_.inflation_margin_m = margin_m;
  compute_penalties();
  built_ = false;  // the next update() rebuilds every cell
  return true;
}

double Costmap::obstacle_distance_m(CellIndex c) const {
  return std::sqrt(static_cast<double>(squared_distance_[index(c)])) * resolution_m_;
}

Costmap::BuildResult Costmap::build(const OccupancyGrid& grid) {
  if (cost_.empty()) return BuildResult::not_reserved;
  if (grid.width() != width_ || grid.height() != height_ || grid.resolution_m() != resolution_m_)
    return BuildResult::size_mismatch;
  origin_ = grid.origin();
  const std::size_t w = static_cast<std::size_t>(width_);
  const std::size_t h = static_cast<std::size_t>(height_);
  const std::int64_t sat = saturation_squared_cells_;
  const auto sat_cells =
      static_cast<std::int32_t>(std::llround(std::sqrt(static_cast<double>(sat))));

  // Pass 1, along columns, row by row so memory is read in order: distance in cells to the
  // nearest occupied cell in the same column, saturated.
  for (std::size_t y = 0; y < h; ++y) {
    for (std::size_t x = 0; x < w; ++x) {
      const std::size_t i = y * w + x;
      std::int32_t d = sat_cells;
      if (grid.state_at(i) == CellState::occupied) {
        d = 0;
      } else if (y > 0) {
        d = std::min<std::int32_t>(sat_cells, squared_distance_[i - w] + 1);
      }
      squared_distance_[i] = static_cast<std::uint16_t>(d);
    }
  }
  for (std::size_t y = h - 1; y-- > 0;) {
    for (std::size_t x = 0; x < w; ++x) {
      const std::size_t i = y * w + x;
      squared_distance_[i] = static_cast<std::uint16_t>(
          std::min<std::int32_t>(squared_distance_[i], squared_distance_[i + w] + 1));
    }
  }

  // Pass 2, along rows: lower envelope of parabolas (Felzenszwalb & Huttenlocher) over the
  // squared column distances. Values are integers and the breakpoints are computed from exact
  // integer numerators, so the result is the exact squared Euclidean distance where below the
  // saturation (a saturated input can only produce a saturated output).
  std::int64_t* f = line_values_.data();
  std::int32_t* v = envelope_vertex_.data();
  double* z = envelope_boundary_.data();
  std::int64_t* out = line_output_.data();
  for (std::size_t y = 0; y < h; ++y) {
    std::uint16_t* row = squared_distance_.data() + y * w;
    for (std::size_t x = 0; x < w; ++x) {
      const std::int64_t g = row[x];
      f[x] = std::min<std::int64_t>(g * g, sat);
    }
    lower_envelope(f, w, sat, v, z, out);
    for (std::size_t x = 0; x < w; ++x) row[x] = static_cast<std::uint16_t>(out[x]);
  }

  const std::uint8_t unknown_penalty =
      options_.unknown_traversable ? penalty_from_factor(options_.unknown_factor) : kLethal;
  const std::size_t cells = w * h;
  for (std::size_t i = 0; i < cells; ++i) {
    std::uint8_t p = penalty_by_squared_distance_[static_cast<std::size_t>(squared_distance_[i])];
    if (p != kLethal && grid.state_at(i) == CellState::unknown) p = std::max(p, unknown_penalty);
    cost_[i] = p;
  }
  built_ = true;
  return BuildResult::built;
}

Costmap::BuildResult Costmap::update(const OccupancyGrid& grid, const CellBox& changed) {
  if (!built_) return build(grid);
  const BuildResult result = begin_update(grid, changed);
  if (result != BuildResult::built) return result;
  std::uint64_t work_units = 0;
  step_update(grid, std::numeric_limits<std::size_t>::max(), work_units);
  return BuildResult::built;
}

Costmap::BuildResult Costmap::begin_update(const OccupancyGrid& grid, const CellBox& changed) {
  stage_ = UpdateStage::idle;
  if (cost_.empty()) return BuildResult::not_reserved;
  if (grid.width() != width_ || grid.height() != height_ || grid.resolution_m() != resolution_m_)
    return BuildResult::size_mismatch;
  origin_ = grid.origin();
  const std::int64_t sat = saturation_squared_cells_;
  const auto sat_cells =
      static_cast<std::int32_t>(std::llround(std::sqrt(static_cast<double>(sat))));
  // R: cells whose distance (and so cost) can change; I: cells whose obstacles can reach R.
  const auto clip = [&](CellBox b) {
    return CellBox{std::max(0, b.min_x), std::max(0, b.min_y), std::min(width_ - 1, b.max_x),
                   std::min(height_ - 1, b.max_y)};
  };
  const CellBox box = built_ ? changed : CellBox{0, 0, width_ - 1, height_ - 1};
  if (box.empty()) return BuildResult::built;
  update_r_ = clip(box.expanded(sat_cells));
  update_in_ = clip(box.expanded(2 * sat_cells));
  if (update_r_.empty()) return BuildResult::built;
  stage_ = UpdateStage::columns_down;
  next_row_ = update_in_.min_y;
  return BuildResult::built;
}

bool Costmap::step_update(const OccupancyGrid& grid, std::size_t max_cells,
                          std::uint64_t& work_units) {
  if (stage_ == UpdateStage::idle) return true;
  const std::int64_t sat = saturation_squared_cells_;
  const auto sat_cells =
      static_cast<std::int32_t>(std::llround(std::sqrt(static_cast<double>(sat))));
  const std::size_t w = static_cast<std::size_t>(width_);
  const CellBox& r = update_r_;
  const CellBox& in = update_in_;
  const std::size_t in_span = static_cast<std::size_t>(in.max_x - in.min_x + 1);
  std::size_t done = 0;
  // Whole rows: at least one per call, then more while the slice has room.
  while (stage_ != UpdateStage::idle && (done == 0 || done < max_cells)) {
    const int y = next_row_;
    if (stage_ == UpdateStage::columns_down) {
      // Pass 1 over I, column distances into scratch (the final distances outside R must
      // survive): downward...
      for (int x = in.min_x; x <= in.max_x; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x);
        std::int32_t d = sat_cells;
        if (grid.state_at(i) == CellState::occupied)
          d = 0;
        else if (y > in.min_y)
          d = std::min<std::int32_t>(sat_cells, column_distance_[i - w] + 1);
        column_distance_[i] = static_cast<std::uint16_t>(d);
      }
      done += in_span;
      if (++next_row_ > in.max_y) {
        stage_ = UpdateStage::columns_up;
        next_row_ = in.max_y - 1;
      }
    } else if (stage_ == UpdateStage::columns_up) {
      // ... then upward.
      if (y >= in.min_y) {
        for (int x = in.min_x; x <= in.max_x; ++x) {
          const std::size_t i = static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x);
          column_distance_[i] = static_cast<std::uint16_t>(
              std::min<std::int32_t>(column_distance_[i], column_distance_[i + w] + 1));
        }
        done += in_span;
      }
      if (--next_row_ < in.min_y) {
        stage_ = UpdateStage::rows;
        next_row_ = r.min_y;
      }
    } else {
      // Pass 2 on the rows of R over the columns of I; results written for R only.
      std::int64_t* f = line_values_.data();
      std::int32_t* v = envelope_vertex_.data();
      double* z = envelope_boundary_.data();
      std::int64_t* out = line_output_.data();
      const std::uint8_t unknown_penalty =
          options_.unknown_traversable ? penalty_from_factor(options_.unknown_factor) : kLethal;
      const std::uint16_t* column =
          column_distance_.data() + static_cast<std::size_t>(y) * w + in.min_x;
      for (std::size_t x = 0; x < in_span; ++x) {
        const std::int64_t g = column[x];
        f[x] = std::min<std::int64_t>(g * g, sat);
      }
      lower_envelope(f, in_span, sat, v, z, out);
      for (int x = r.min_x; x <= r.max_x; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x);
        squared_distance_[i] = static_cast<std::uint16_t>(out[x - in.min_x]);
        std::uint8_t p =
            penalty_by_squared_distance_[static_cast<std::size_t>(squared_distance_[i])];
        if (p != kLethal && grid.state_at(i) == CellState::unknown)
          p = std::max(p, unknown_penalty);
        cost_[i] = p;
      }
      done += 2 * in_span;
      if (++next_row_ > r.max_y) {
        stage_ = UpdateStage::idle;
        built_ = true;
      }
    }
  }
  work_units += done;
  return stage_ == UpdateStage::idle;
}

}  // namespace sae::algos
