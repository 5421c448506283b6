#include "algos/motion/local_clearance_field.hpp"

#include <algorithm>
#include <cmath>

#include "algos/motion/motion_math.hpp"
#include "hal/support/deterministic_math.hpp"

namespace sae::algos {

using motion_detail::finite;
using motion_detail::kInfinity;
using motion_detail::squared_distance;

std::size_t LocalClearanceField::cells_per_side(double window_m, double resolution_m) {
  return static_cast<std::size_t>(std::ceil(window_m / resolution_m));
}

std::size_t LocalClearanceField::bytes_required(double window_m, double resolution_m,
                                                std::size_t max_scan_beams) {
  const std::size_t side = cells_per_side(window_m, resolution_m);
  return 2 * FixedVector<std::int32_t>::bytes_for(side * side) +
         2 * FixedVector<Point2>::bytes_for(side * side) +
         FixedVector<Point2>::bytes_for(max_scan_beams);
}

void LocalClearanceField::reserve(double window_m, double resolution_m,
                                  std::size_t max_scan_beams) {
  window_m_ = window_m;
  resolution_m_ = resolution_m;
  const std::size_t side = cells_per_side(window_m, resolution_m);
  side_ = static_cast<int>(side);
  field_site_.reserve_capacity(side * side);
  field_site_.resize(side * side, -1);
  sites_.reserve_capacity(side * side);
  unobserved_field_site_.reserve_capacity(side * side);
  unobserved_field_site_.resize(side * side, -1);
  unobserved_sites_.reserve_capacity(side * side);
  scan_points_.reserve_capacity(max_scan_beams);
}

std::uint64_t LocalClearanceField::work_units_per_build() const {
  return 4 * static_cast<std::uint64_t>(side_) * static_cast<std::uint64_t>(side_);
}

void LocalClearanceField::build_obstacles(const Pose2& pose, const LiveScan& scan,
                                          const OccupancyGrid* grid) {
  const int side = side_;
  const double resolution = resolution_m_;
  const double half_m = 0.5 * side * resolution;
  origin_ = {pose.x - half_m, pose.y - half_m};
  std::fill(field_site_.begin(), field_site_.end(), -1);
  sites_.clear();
  scan_points_.clear();

  // One site per cell (the first one seen; scan before map so the live view wins): this bounds
  // the site count by the cell count, so the site buffer can never overflow.
  const auto add_obstacle_site = [this](Point2 point) { add_site(point, field_site_, sites_); };

  if (scan.ranges_m != nullptr && scan.geometry != nullptr) {
    const ScanGeometry& geometry = *scan.geometry;
    const Pose2 to_base = pose.inverse();
    for (std::size_t beam = 0; beam < geometry.beam_count(); ++beam) {
      const double range = static_cast<double>(scan.ranges_m[beam]);
      if (!finite(range) || !(range > 0.0)) continue;
      const double bearing = geometry.bearing_rad(beam);
      const CosSin direction = cos_sin(bearing);
      const Point2 in_base =
          geometry.mount().transform({range * direction.cos, range * direction.sin});
      const Point2 in_map = scan.pose.transform(in_base);
      scan_points_.push_back(to_base.transform(in_map));
      add_obstacle_site(in_map);
    }
  }

  if (grid != nullptr && grid->cell_count() > 0) {
    const CellIndex low = grid->cell_at(origin_);
    const CellIndex high =
        grid->cell_at({origin_.x + side * resolution, origin_.y + side * resolution});
    const int x0 = std::max(low.x, 0), y0 = std::max(low.y, 0);
    const int x1 = std::min(high.x, grid->width() - 1), y1 = std::min(high.y, grid->height() - 1);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        if (grid->state({x, y}) == CellState::occupied) add_obstacle_site(grid->center_of({x, y}));
      }
    }
  }

  propagate_sites(field_site_, sites_);
}

void LocalClearanceField::add_site(Point2 point, FixedVector<std::int32_t>& field,
                                   FixedVector<Point2>& sites) const {
  const double fx = std::floor((point.x - origin_.x) / resolution_m_);
  const double fy = std::floor((point.y - origin_.y) / resolution_m_);
  if (fx < 0.0 || fy < 0.0 || fx >= side_ || fy >= side_) return;
  const std::size_t cell =
      static_cast<std::size_t>(fy) * static_cast<std::size_t>(side_) + static_cast<std::size_t>(fx);
  if (field[cell] >= 0) return;
  if (!sites.push_back(point)) return;
  field[cell] = static_cast<std::int32_t>(sites.size() - 1);
}

void LocalClearanceField::propagate_sites(FixedVector<std::int32_t>& field,
                                          const FixedVector<Point2>& sites) const {
  const int side = side_;
  const double resolution = resolution_m_;
  // Nearest-site propagation (Danielsson-style two-pass sweep): each cell ends with (nearly) its
  // nearest site, and clearances are exact distances to that site, not chamfer approximations.
  auto centre = [this, resolution](int x, int y) {
    return Point2{origin_.x + (x + 0.5) * resolution, origin_.y + (y + 0.5) * resolution};
  };
  auto relax = [&field, &sites, side](int x, int y, int nx, int ny, Point2 at, double& best_d2) {
    if (nx < 0 || ny < 0 || nx >= side || ny >= side) return;
    const std::int32_t candidate =
        field[static_cast<std::size_t>(ny) * static_cast<std::size_t>(side) +
              static_cast<std::size_t>(nx)];
    if (candidate < 0) return;
    const double d2 = squared_distance(at, sites[static_cast<std::size_t>(candidate)]);
    if (d2 < best_d2) {
      best_d2 = d2;
      field[static_cast<std::size_t>(y) * static_cast<std::size_t>(side) +
            static_cast<std::size_t>(x)] = candidate;
    }
  };
  auto current_d2 = [&field, &sites, side](int x, int y, Point2 at) {
    const std::int32_t s = field[static_cast<std::size_t>(y) * static_cast<std::size_t>(side) +
                                 static_cast<std::size_t>(x)];
    return s < 0 ? kInfinity : squared_distance(at, sites[static_cast<std::size_t>(s)]);
  };
  if (sites.empty()) return;
  for (int y = 0; y < side; ++y) {
    for (int x = 0; x < side; ++x) {
      const Point2 at = centre(x, y);
      double d2 = current_d2(x, y, at);
      relax(x, y, x - 1, y, at, d2);
      relax(x, y, x - 1, y - 1, at, d2);
      relax(x, y, x, y - 1, at, d2);
      relax(x, y, x + 1, y - 1, at, d2);
    }
    for (int x = side - 1; x >= 0; --x) {
      const Point2 at = centre(x, y);
      double d2 = current_d2(x, y, at);
      relax(x, y, x + 1, y, at, d2);
    }
  }
  for (int y = side - 1; y >= 0; --y) {
    for (int x = side - 1; x >= 0; --x) {
      const Point2 at = centre(x, y);
      double d2 = current_d2(x, y, at);
      relax(x, y, x + 1, y, at, d2);
      relax(x, y, x + 1, y + 1, at, d2);
      relax(x, y, x, y + 1, at, d2);
      relax(x, y, x - 1, y + 1, at, d2);
    }
    for (int x = 0; x < side; ++x) {
      const Point2 at = centre(x, y);
      double d2 = current_d2(x, y, at);
      relax(x, y, x - 1, y, at, d2);
    }
  }
}

void LocalClearanceField::build_unobserved(bool enabled, Point2 position, const LiveScan& scan,
                                           const OccupancyGrid* grid, double footprint_m,
                                           double travel_m) {
  std::fill(unobserved_field_site_.begin(), unobserved_field_site_.end(), -1);
  unobserved_sites_.clear();
  if (!enabled || grid == nullptr || grid->cell_count() == 0) return;
  const double half_cell_m = 0.5 * grid->resolution_m();
  unobserved_half_cell_m_ = half_cell_m;
  // Only cells a rollout or the backoff can reach matter; farther ones would only cost work.
  const double reach_m = travel_m + footprint_m + 2.0 * half_cell_m;
  const CellIndex low = grid->cell_at({position.x - reach_m, position.y - reach_m});
  const CellIndex high = grid->cell_at({position.x + reach_m, position.y + reach_m});
  const int x0 = std::max(low.x, 0), y0 = std::max(low.y, 0);
  const int x1 = std::min(high.x, grid->width() - 1), y1 = std::min(high.y, grid->height() - 1);
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      if (grid->state({x, y}) != CellState::unknown) continue;
      const Point2 c = grid->center_of({x, y});
      const double dx = std::max(0.0, std::fabs(c.x - position.x) - half_cell_m);
      const double dy = std::max(0.0, std::fabs(c.y - position.y) - half_cell_m);
      const double square_m = sae::length(dx, dy);
      // Under the footprint now: the robot stands there, so it is free whatever the map says.
      if (square_m < footprint_m || square_m > reach_m) continue;
      if (scan_clears(scan, c)) continue;
      add_site(c, unobserved_field_site_, unobserved_sites_);
    }
  }
  propagate_sites(unobserved_field_site_, unobserved_sites_);
}

bool LocalClearanceField::scan_clears(const LiveScan& scan, Point2 point) const {
  // The live frame looks at the whole cell now: it lies inside the field of view, beyond the
  // sensor's blind near range, and every beam across its bearing span either returned beyond its
  // farthest corner or returned nothing (an obstacle within [min, max] range would have returned).
  // A cell any part of which is nearer than the minimum range is never cleared: an obstacle there
  // gives no return at all.
  if (scan.ranges_m == nullptr || scan.geometry == nullptr) return false;
  const ScanGeometry& geometry = *scan.geometry;
  const std::size_t beams = geometry.beam_count();
  if (beams == 0) return false;
  const Pose2 sensor = scan.pose.compose(geometry.mount());
  const Pose2 to_sensor = sensor.inverse();
  const double h = unobserved_half_cell_m_;
  const double near_dx = std::max(0.0, std::fabs(point.x - sensor.x) - h);
  const double near_dy = std::max(0.0, std::fabs(point.y - sensor.y) - h);
  if (sae::length(near_dx, near_dy) < geometry.options().min_range_m) return false;
  // Bearings fall with the beam index (image columns grow to the right).
  const double left_rad = geometry.bearing_rad(0), right_rad = geometry.bearing_rad(beams - 1);
  double lo_rad = kInfinity, hi_rad = -kInfinity, far_m = 0.0;
  for (const Point2 corner : {Point2{point.x - h, point.y - h}, Point2{point.x + h, point.y - h},
                              Point2{point.x - h, point.y + h}, Point2{point.x + h, point.y + h}}) {
    const Point2 local = to_sensor.transform(corner);
    if (!(local.x > 0.0)) return false;
    const double bearing = sae::atan2(local.y, local.x);
    if (bearing > left_rad || bearing < right_rad) return false;
    lo_rad = std::min(lo_rad, bearing);
    hi_rad = std::max(hi_rad, bearing);
    far_m = std::max(far_m, sae::length(local.x, local.y));
  }
  if (far_m > geometry.options().max_range_m) return false;
  for (std::size_t beam = 0; beam < beams; ++beam) {
    const double bearing = geometry.bearing_rad(beam);
    if (bearing > hi_rad) continue;
    if (bearing < lo_rad) break;
    const double range = static_cast<double>(scan.ranges_m[beam]);
    if (!finite(range) || range < 0.0) return false;
    if (range > 0.0 && !(range > far_m)) return false;
  }
  return true;
}

double LocalClearanceField::nearest_site_m(const FixedVector<std::int32_t>& field,
                                           const FixedVector<Point2>& sites, Point2 point,
                                           double half_cell_m) const {
  const double far_m = 0.5 * window_m_;
  if (side_ <= 0 || sites.empty()) return far_m;
  const double resolution = resolution_m_;
  const double fx = std::floor((point.x - origin_.x) / resolution);
  const double fy = std::floor((point.y - origin_.y) / resolution);
  if (!(fx >= 0.0 && fy >= 0.0 && fx < side_ && fy < side_)) return far_m;
  const int cx = static_cast<int>(fx), cy = static_cast<int>(fy);
  // The sweep leaves each cell a site that is nearest for its centre, not for every point of the
  // cell, and sparse sites make the propagation miss now and then; the 3 x 3 neighbourhood cuts
  // both errors to well under a centimetre near obstacles at nine lookups.
  double best_d2 = kInfinity;
  for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, side_ - 1); ++y) {
    for (int x = std::max(cx - 1, 0); x <= std::min(cx + 1, side_ - 1); ++x) {
      const std::int32_t site =
          field[static_cast<std::size_t>(y) * static_cast<std::size_t>(side_) +
                static_cast<std::size_t>(x)];
      if (site < 0) continue;
      const Point2 q = sites[static_cast<std::size_t>(site)];
      // Sites stand for points (scan endpoints, cell centres) or, with half_cell_m > 0, squares.
      const double dx = std::max(0.0, std::fabs(point.x - q.x) - half_cell_m);
      const double dy = std::max(0.0, std::fabs(point.y - q.y) - half_cell_m);
      best_d2 = std::min(best_d2, dx * dx + dy * dy);
    }
  }
  return best_d2 == kInfinity ? far_m : std::min(far_m, std::sqrt(best_d2));
}

double LocalClearanceField::clearance_at(Point2 point) const {
  return nearest_site_m(field_site_, sites_, point, 0.0);
}

double LocalClearanceField::unobserved_clearance_at(Point2 point) const {
  return nearest_site_m(unobserved_field_site_, unobserved_sites_, point, unobserved_half_cell_m_);
}

}  // namespace sae::algos
