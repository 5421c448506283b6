#include "algos/planning/viewpoint.hpp"

#include <algorithm>
#include <cmath>

#include "algos/mapping/grid_line.hpp"
#include "hal/support/deterministic_math.hpp"
#include "hal/support/enum_name.hpp"

namespace sae::algos {

Status ViewpointOptions::validate() const {
  ValidationReport report("viewpoint generator");
  report.require_range("sensor_range_m", sensor_range_m, 0.1, 50.0, "m");
  report.require_range("min_distance_m", min_distance_m, 0.0, 50.0, "m");
  report.require_range("max_distance_m", max_distance_m, 0.0, 50.0, "m");
  report.require(min_distance_m <= max_distance_m, "min_distance_m must be <= max_distance_m");
  report.require_range("fallback_max_distance_m", fallback_max_distance_m, 0.0, 50.0, "m");
  report.require(max_distance_m <= fallback_max_distance_m,
                 "max_distance_m must be <= fallback_max_distance_m");
  report.require(fallback_max_distance_m <= sensor_range_m,
                 "fallback_max_distance_m must be <= sensor_range_m");
  report.require_range("preferred_distance_m", preferred_distance_m, 0.0, 50.0, "m");
  report.require_range("ring_step_m", ring_step_m, 0.01, 10.0, "m");
  report.require(angles_per_ring >= 1 && angles_per_ring <= 360,
                 "angles_per_ring = " + std::to_string(angles_per_ring) + " must lie in [1, 360]");
  report.require_range("fov_rad", fov_rad, 0.01, 2.0 * kPi, "rad");
  report.require_range("unknown_clearance_m", unknown_clearance_m, 0.0, 2.0, "m");
  report.require(max_visibility_samples >= 1 && max_visibility_samples <= 1024,
                 "max_visibility_samples = " + std::to_string(max_visibility_samples) +
                     " must lie in [1, 1024]");
  report.require(max_candidates_total >= 1, "max_candidates_total must be >= 1");
  return report.status();
}

const char* to_string(ViewpointStatus status) {
  return enum_name(status, {"valid", "not_reachable", "no_clearance", "out_of_range",
                            "no_line_of_sight", "capacity"});
}

namespace {
std::size_t ring_count(const ViewpointOptions& o) {
  return static_cast<std::size_t>(
             std::floor((o.max_distance_m - o.min_distance_m) / o.ring_step_m + 1e-9)) +
         1;
}
std::size_t fallback_ring_count(const ViewpointOptions& o) {
  const double span = o.fallback_max_distance_m - o.max_distance_m;
  if (span < o.ring_step_m - 1e-9) return 0;
  return static_cast<std::size_t>(std::floor(span / o.ring_step_m + 1e-9));
}
int disc_radius_cells(const ViewpointOptions& o, double resolution_m) {
  return static_cast<int>(std::ceil(o.unknown_clearance_m / resolution_m - 1e-9));
}
}  // namespace

std::size_t ViewpointGenerator::bytes_required(const ViewpointOptions& options,
                                               std::size_t max_viewpoints, double resolution_m) {
  const std::size_t rings = ring_count(options) + fallback_ring_count(options);
  const int r = resolution_m > 0.0 ? disc_radius_cells(options, resolution_m) : 0;
  const std::size_t disc = static_cast<std::size_t>((2 * r + 1) * (2 * r + 1));
  return FixedVector<Candidate>::bytes_for(rings *
                                           static_cast<std::size_t>(options.angles_per_ring)) +
         FixedVector<CellIndex>::bytes_for(disc) +
         FixedVector<Viewpoint>::bytes_for(max_viewpoints) +
         FixedVector<CellIndex>::bytes_for(
             static_cast<std::size_t>(options.max_visibility_samples));
}

Status ViewpointGenerator::reserve(const ViewpointOptions& options, std::size_t max_viewpoints,
                                   double resolution_m) {
  const Status valid = options.validate();
  if (!valid) return valid;
  if (!(resolution_m > 0.0) || !std::isfinite(resolution_m))
    return Status::error("viewpoint generator: resolution_m must be > 0");
  if (max_viewpoints == 0) return Status::error("viewpoint generator: max_viewpoints must be >= 1");
  options_ = options;
  resolution_m_ = resolution_m;
  const std::size_t rings = ring_count(options);
  const std::size_t angles = static_cast<std::size_t>(options.angles_per_ring);
  const std::size_t fallback_rings = fallback_ring_count(options);
  pattern_.reserve_capacity((rings + fallback_rings) * angles);
  // Ring order: closest to the preferred distance first, then the smaller radius.
  for (std::size_t placed = 0; placed < rings; ++placed) {
    std::size_t pick = rings;
    double pick_radius = 0.0;
    for (std::size_t k = 0; k < rings; ++k) {
      const double radius = options.min_distance_m + static_cast<double>(k) * options.ring_step_m;
      bool used = false;
      for (const Candidate& c : pattern_) used = used || c.radius_m == radius;
      if (used) continue;
      const double key = std::fabs(radius - options.preferred_distance_m);
      if (pick == rings || key < std::fabs(pick_radius - options.preferred_distance_m)) {
        pick = k;
        pick_radius = radius;
      }
    }
    for (std::size_t a = 0; a < angles; ++a) {
      const double angle = 2.0 * kPi * static_cast<double>(a) / static_cast<double>(angles);
      pattern_.push_back(
          {pick_radius * sae::cos(angle), pick_radius * sae::sin(angle), pick_radius, false});
    }
  }
  for (std::size_t k = 1; k <= fallback_rings; ++k) {
    const double radius = options.max_distance_m + static_cast<double>(k) * options.ring_step_m;
    for (std::size_t a = 0; a < angles; ++a) {
      const double angle = 2.0 * kPi * static_cast<double>(a) / static_cast<double>(angles);
      pattern_.push_back({radius * sae::cos(angle), radius * sae::sin(angle), radius, true});
    }
  }
  const int r = disc_radius_cells(options, resolution_m);
  disc_.reserve_capacity(static_cast<std::size_t>((2 * r + 1) * (2 * r + 1)));
  const double limit = options.unknown_clearance_m / resolution_m;
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      if (std::sqrt(static_cast<double>(dx * dx + dy * dy)) <= limit + 1e-9)
        disc_.push_back({dx, dy});
  viewpoints_.reserve_capacity(max_viewpoints);
  in_view_.reserve_capacity(static_cast<std::size_t>(options.max_visibility_samples));
  return Status::ok();
}

bool ViewpointGenerator::line_of_sight(const OccupancyGrid& grid, CellIndex from, CellIndex to) {
  // Bresenham; the end cells are not tested (the target is an unknown frontier cell).
  GridLine line(from, to);
  for (;;) {
    if (line.at_end()) return true;
    line.step();
    if (line.at_end()) return true;
    const CellIndex c = line.cell();
    if (!grid.contains(c) || grid.state(c) != CellState::free) return false;
  }
}

bool ViewpointGenerator::clear_of_unknown(const OccupancyGrid& grid, CellIndex c) const {
  for (const CellIndex& o : disc_) {
    const CellIndex n{c.x + o.x, c.y + o.y};
    if (grid.state_or_unknown(n) == CellState::unknown) return false;
  }
  return true;
}

Viewpoint ViewpointGenerator::evaluate(const OccupancyGrid& grid, const Costmap& costmap,
                                       const FrontierDetector& detector, std::size_t frontier_index,
                                       std::size_t& budget) {
  const Frontier& f = detector.frontier(frontier_index);
  Viewpoint best;
  best.frontier_index = static_cast<std::uint16_t>(frontier_index);
  const std::size_t count = f.cell_count;
  const std::size_t samples =
      std::min(count, static_cast<std::size_t>(options_.max_visibility_samples));
  const double half_fov = 0.5 * options_.fov_rad;
  bool any_reachable = false, any_clear = false, any_in_view = false;
  int best_score = 0;
  for (const Candidate& cand : pattern_) {
    if (cand.fallback && best_score > 0) break;
    if (budget == 0) {
      if (best_score > 0) break;
      best.status = ViewpointStatus::capacity;
      return best;
    }
    --budget;
    ++candidates_evaluated_;
    const CellIndex cell = grid.cell_at({f.anchor.x + cand.dx_m, f.anchor.y + cand.dy_m});
    if (!grid.contains(cell) || grid.state(cell) != CellState::free || !detector.reachable(cell))
      continue;
    any_reachable = true;
    if (!costmap.contains(cell) || costmap.lethal(cell)) continue;
    if (options_.unknown_clearance_m > 0.0 && !clear_of_unknown(grid, cell)) continue;
    any_clear = true;
    const Point2 p = grid.center_of(cell);
    const double yaw = sae::atan2(f.anchor.y - p.y, f.anchor.x - p.x);
    // Samples in range and field of view first (cheap): their count bounds the score, and only
    // a strictly higher score replaces the best, so lines of sight are traced only while the
    // candidate can still win. The result is the same as tracing every one.
    in_view_.clear();
    for (std::size_t s = 0; s < samples; ++s) {
      const CellIndex target = detector.frontier_cell(f, (s * count) / samples);
      const Point2 q = grid.center_of(target);
      if (distance(p, q) > options_.sensor_range_m) continue;
      if (std::fabs(wrap_angle(sae::atan2(q.y - p.y, q.x - p.x) - yaw)) > half_fov) continue;
      in_view_.push_back(target);
    }
    if (!in_view_.empty()) any_in_view = true;
    int score = 0;
    int remaining = static_cast<int>(in_view_.size());
    for (const CellIndex& target : in_view_) {
      if (score + remaining <= best_score) break;
      --remaining;
      if (line_of_sight(grid, cell, target)) ++score;
    }
    if (score > best_score) {
      best_score = score;
      best.pose = {p.x, p.y, yaw};
      best.cell = cell;
      best.visible_samples = score;
      best.evaluated_samples = static_cast<int>(samples);
      best.distance_to_centroid_m = distance(p, f.centroid);
      // Nothing can beat seeing every sample (a later candidate must score strictly more).
      if (score == static_cast<int>(samples)) break;
    }
  }
  if (best_score > 0) {
    best.status = ViewpointStatus::valid;
  } else if (!any_reachable) {
    best.status = ViewpointStatus::not_reachable;
  } else if (!any_clear) {
    best.status = ViewpointStatus::no_clearance;
  } else if (!any_in_view) {
    best.status = ViewpointStatus::out_of_range;
  } else {
    best.status = ViewpointStatus::no_line_of_sight;
  }
  return best;
}

std::size_t ViewpointGenerator::generate(const OccupancyGrid& grid, const Costmap& costmap,
                                         const FrontierDetector& detector) {
  viewpoints_.clear();
  candidates_evaluated_ = 0;
  std::size_t budget = options_.max_candidates_total;
  std::size_t valid = 0;
  for (std::size_t i = 0; i < detector.frontier_count(); ++i) {
    const Viewpoint v = evaluate(grid, costmap, detector, i, budget);
    if (!viewpoints_.push_back(v)) break;
    if (v.status == ViewpointStatus::valid) ++valid;
  }
  return valid;
}

}  // namespace sae::algos
