#include "algos/motion/motion_planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "hal/core/deterministic_math.hpp"

namespace sae::algos {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Waypoints farther than this from the map origin are refused (invalid_plan_value): a home's
// map spans tens of metres, and at 1e6 m a 5 cm step still moves a double (its spacing there is
// 1e-10 m), so no arc-length loop can stall on a step too small to count.
constexpr double kMaxWaypointCoordinateM = 1.0e6;

bool finite(double value) { return std::isfinite(value); }

// A plan's time budget in nanoseconds, saturated: a finite but absurd timeout (7e141 s given, or
// the automatic one of a 1e300 rad turn) must read as "very long"; hal::from_seconds() casts it
// to int64, which is undefined behaviour beyond 292 years (found by fuzz_motion_planner).
hal::TimeNs timeout_ns(double timeout_s) {
  constexpr double kMaxSeconds = 9.2e9;  // 292 years, inside int64 nanoseconds
  return timeout_s >= kMaxSeconds ? std::numeric_limits<hal::TimeNs>::max()
                                  : hal::from_seconds(timeout_s);
}

double clamp(double value, double lo, double hi) { return std::min(std::max(value, lo), hi); }

double squared_distance(Point2 a, Point2 b) {
  const double dx = a.x - b.x, dy = a.y - b.y;
  return dx * dx + dy * dy;
}

double point_segment_distance(Point2 p, Point2 a, Point2 b) {
  const double ex = b.x - a.x, ey = b.y - a.y;
  const double length_squared = ex * ex + ey * ey;
  double t = 0.0;
  if (length_squared > 1e-18)
    t = clamp(((p.x - a.x) * ex + (p.y - a.y) * ey) / length_squared, 0.0, 1.0);
  return sae::length(p.x - (a.x + t * ex), p.y - (a.y + t * ey));
}

// Moves `value` toward `target` by at most `step`.
double approach(double value, double target, double step) {
  return clamp(target, value - step, value + step);
}

}  // namespace

const char* to_string(MotionOutcome outcome) {
  switch (outcome) {
    case MotionOutcome::idle:
      return "idle";
    case MotionOutcome::active:
      return "active";
    case MotionOutcome::reached:
      return "reached";
    case MotionOutcome::failed_blocked:
      return "failed_blocked";
    case MotionOutcome::failed_timeout:
      return "failed_timeout";
    case MotionOutcome::failed_no_progress:
      return "failed_no_progress";
    case MotionOutcome::preempted:
      return "preempted";
    case MotionOutcome::cancelled:
      return "cancelled";
    case MotionOutcome::rejected:
      return "rejected";
  }
  return "unknown";
}

const char* to_string(MotionFailure failure) {
  switch (failure) {
    case MotionFailure::none:
      return "none";
    case MotionFailure::no_admissible_trajectory:
      return "no_admissible_trajectory";
    case MotionFailure::timeout:
      return "timeout";
    case MotionFailure::no_progress:
      return "no_progress";
    case MotionFailure::empty_path:
      return "empty_path";
    case MotionFailure::path_capacity_exceeded:
      return "path_capacity_exceeded";
    case MotionFailure::invalid_plan_value:
      return "invalid_plan_value";
    case MotionFailure::not_reserved:
      return "not_reserved";
  }
  return "unknown";
}

const char* to_string(MotionMode mode) {
  switch (mode) {
    case MotionMode::idle:
      return "idle";
    case MotionMode::following:
      return "following";
    case MotionMode::turning_to_path:
      return "turning_to_path";
    case MotionMode::final_rotation:
      return "final_rotation";
    case MotionMode::rotating:
      return "rotating";
    case MotionMode::stopping:
      return "stopping";
    case MotionMode::recovery_rotation:
      return "recovery_rotation";
    case MotionMode::recovery_backoff:
      return "recovery_backoff";
  }
  return "unknown";
}

Status MotionOptions::validate() const {
  ValidationReport r("motion planner");
  r.require(path_capacity >= 1 && path_capacity <= (1u << 20),
            "path_capacity must be within [1, 1048576] waypoints");
  r.require(max_scan_beams >= 1 && max_scan_beams <= 8192,
            "max_scan_beams must be within [1, 8192] beams");
  r.require_range("control_period_s", control_period_s, 0.005, 1.0, "s");
  r.require_range("max_linear_m_s", max_linear_m_s, 0.01, 5.0, "m/s");
  r.require_range("max_angular_rad_s", max_angular_rad_s, 0.05, 10.0, "rad/s");
  r.require_range("rotation_rate_rad_s", rotation_rate_rad_s, 0.01, 5.0, "rad/s");
  r.require_range("horizon_s", horizon_s, 0.2, 5.0, "s");
  r.require_range("window_s", window_s, 0.01, 5.0, "s");
  r.require_range("sim_step_s", sim_step_s, 0.01, 0.5, "s");
  r.require(!(horizon_s / sim_step_s > 200.0), "horizon_s / sim_step_s must be at most 200 steps");
  r.require(sim_step_s <= horizon_s, "sim_step_s must not exceed horizon_s");
  r.require(linear_samples >= 2 && linear_samples <= 51, "linear_samples must be within [2, 51]");
  r.require(angular_samples >= 3 && angular_samples <= 101,
            "angular_samples must be within [3, 101]");
  r.require_range("footprint_radius_m", footprint_radius_m, 0.01, 2.0, "m");
  r.require_range("safety_margin_m", safety_margin_m, 0.0, 1.0, "m");
  r.require_range("stop_margin_m", stop_margin_m, 0.0, 0.5, "m");
  r.require_range("clearance_cap_m", clearance_cap_m, 0.01, 2.0, "m");
  r.require(finite(unobserved_margin_m) && unobserved_margin_m <= 0.5,
            "unobserved_margin_m must be a finite number of metres at most 0.5 (negative: off)");
  r.require_range("lookahead_m", lookahead_m, 0.05, 5.0, "m");
  r.require_range("projection_search_m", projection_search_m, 0.1, 20.0, "m");
  r.require_range("rotate_in_place_enter_rad", rotate_in_place_enter_rad, 0.1, kPi, "rad");
  r.require_range("rotate_in_place_exit_rad", rotate_in_place_exit_rad, 0.01, kPi, "rad");
  r.require(rotate_in_place_exit_rad <= rotate_in_place_enter_rad,
            "rotate_in_place_exit_rad must not exceed rotate_in_place_enter_rad");
  r.require_range("slowdown_distance_m", slowdown_distance_m, 0.0, 10.0, "m");
  r.require_range("min_approach_speed_m_s", min_approach_speed_m_s, 0.005, 5.0, "m/s");
  r.require(min_approach_speed_m_s <= max_linear_m_s,
            "min_approach_speed_m_s must not exceed max_linear_m_s");
  r.require_range("weight_carrot_m", weight_carrot_m, 0.0, 100.0, "1/m");
  r.require_range("weight_path_m", weight_path_m, 0.0, 100.0, "1/m");
  r.require_range("weight_heading_rad", weight_heading_rad, 0.0, 100.0, "1/rad");
  r.require_range("weight_clearance", weight_clearance, 0.0, 100.0, "1");
  r.require_range("weight_speed", weight_speed, 0.0, 100.0, "1");
  r.require_range("weight_obstacle_ahead", weight_obstacle_ahead, 0.0, 100.0, "1");
  r.require_range("carrot_search_m", carrot_search_m, 0.0, 20.0, "m");
  r.require_range("detour_max_m", detour_max_m, 0.0, 5.0, "m");
  r.require_range("blocked_speed_m_s", blocked_speed_m_s, 0.0, 1.0, "m/s");
  r.require(blocked_speed_m_s < min_approach_speed_m_s,
            "blocked_speed_m_s must be below min_approach_speed_m_s (else every goal approach "
            "counts as blocked)");
  r.require(blocked_ticks_before_recovery >= 1 && blocked_ticks_before_recovery <= 10000,
            "blocked_ticks_before_recovery must be within [1, 10000] ticks");
  r.require_range("recovery_rotation_rad", recovery_rotation_rad, 0.0, 2.0 * kPi, "rad");
  r.require_range("backoff_distance_m", backoff_distance_m, 0.0, 2.0, "m");
  r.require_range("backoff_speed_m_s", backoff_speed_m_s, 0.005, 1.0, "m/s");
  r.require_range("recovery_reset_distance_m", recovery_reset_distance_m, 0.01, 10.0, "m");
  r.require_range("progress_window_s", progress_window_s, 0.5, 600.0, "s");
  r.require_range("progress_distance_m", progress_distance_m, 0.001, 10.0, "m");
  r.require_range("progress_rotation_rad", progress_rotation_rad, 0.001, 2.0 * kPi, "rad");
  r.require_range("timeout_base_s", timeout_base_s, 0.0, 3600.0, "s");
  r.require_range("timeout_speed_m_s", timeout_speed_m_s, 0.001, 10.0, "m/s");
  r.require_range("timeout_rotation_factor", timeout_rotation_factor, 0.0, 100.0, "1");
  r.require_range("local_window_m", local_window_m, 0.5, 20.0, "m");
  r.require_range("local_resolution_m", local_resolution_m, 0.01, 0.5, "m");
  r.require(!(local_window_m / local_resolution_m > 1000.0),
            "local_window_m / local_resolution_m must be at most 1000 cells per side");
  const double reach_m =
      max_linear_m_s * horizon_s + footprint_radius_m + safety_margin_m + clearance_cap_m;
  r.require(!(0.5 * local_window_m < reach_m),
            "local_window_m must be at least 2 * (max_linear_m_s * horizon_s + footprint_radius_m "
            "+ safety_margin_m + clearance_cap_m) so that every arc stays inside the field");
  r.require_range("stopped_linear_m_s", stopped_linear_m_s, 0.0, 1.0, "m/s");
  r.require_range("stopped_angular_rad_s", stopped_angular_rad_s, 0.0, 1.0, "rad/s");
  r.require_range("yaw_jump_rad", yaw_jump_rad, 0.01, kPi, "rad");
  return r.status();
}

namespace {
std::size_t field_cells_per_side(const MotionOptions& options) {
  return static_cast<std::size_t>(std::ceil(options.local_window_m / options.local_resolution_m));
}
}  // namespace

std::size_t MotionPlanner::bytes_required(const MotionOptions& options) {
  const std::size_t side = field_cells_per_side(options);
  return Plan::bytes_required(options.path_capacity) +
         FixedVector<double>::bytes_for(options.path_capacity) +
         2 * FixedVector<std::int32_t>::bytes_for(side * side) +
         2 * FixedVector<Point2>::bytes_for(side * side) +
         FixedVector<Point2>::bytes_for(options.max_scan_beams);
}

std::uint64_t MotionPlanner::max_work_units_per_update() const {
  const auto side = static_cast<std::uint64_t>(field_cells_);
  const int steps =
      std::max(1, static_cast<int>(std::lround(options_.horizon_s / options_.sim_step_s)));
  return 4 * side * side + static_cast<std::uint64_t>(options_.linear_samples) *
                               static_cast<std::uint64_t>(options_.angular_samples) *
                               static_cast<std::uint64_t>(steps);
}

Status MotionPlanner::reserve(const MotionOptions& options) {
  const Status valid = options.validate();
  if (!valid) return valid;
  options_ = options;
  plan_ = Plan{};
  plan_.reserve(options.path_capacity);
  cumulative_m_.reserve_capacity(options.path_capacity);
  const std::size_t side = field_cells_per_side(options);
  field_cells_ = static_cast<int>(side);
  field_site_.reserve_capacity(side * side);
  field_site_.resize(side * side, -1);
  sites_.reserve_capacity(side * side);
  unobserved_field_site_.reserve_capacity(side * side);
  unobserved_field_site_.resize(side * side, -1);
  unobserved_sites_.reserve_capacity(side * side);
  scan_points_.reserve_capacity(options.max_scan_beams);
  status_ = MotionStatus{};
  have_last_time_ = false;
  have_last_yaw_ = false;
  plan_started_ = false;
  reserved_ = true;
  return Status::ok();
}

MotionFailure MotionPlanner::check_plan(const Plan& plan) const {
  if (!reserved_) return MotionFailure::not_reserved;
  if (!finite(plan.rotation_rad) || !finite(plan.rotation_rate_rad_s) ||
      plan.rotation_rate_rad_s < 0.0 || !finite(plan.position_tolerance_m) ||
      !(plan.position_tolerance_m > 0.0) || !finite(plan.yaw_tolerance_rad) ||
      !(plan.yaw_tolerance_rad > 0.0) || !finite(plan.timeout_s) || plan.timeout_s < 0.0)
    return MotionFailure::invalid_plan_value;
  if (plan.final_yaw_rad && !finite(*plan.final_yaw_rad)) return MotionFailure::invalid_plan_value;
  switch (plan.kind) {
    case PlanKind::follow_path:
      if (plan.path.empty()) return MotionFailure::empty_path;
      if (plan.path.size() > options_.path_capacity) return MotionFailure::path_capacity_exceeded;
      for (const Point2& waypoint : plan.path) {
        if (!finite(waypoint.x) || !finite(waypoint.y) ||
            std::fabs(waypoint.x) > kMaxWaypointCoordinateM ||
            std::fabs(waypoint.y) > kMaxWaypointCoordinateM)
          return MotionFailure::invalid_plan_value;
      }
      return MotionFailure::none;
    case PlanKind::rotate_to_yaw:
      return plan.final_yaw_rad ? MotionFailure::none : MotionFailure::invalid_plan_value;
    case PlanKind::rotate_full_turn:
    case PlanKind::stop:
      return MotionFailure::none;
  }
  return MotionFailure::invalid_plan_value;
}

double MotionPlanner::plan_rate_rad_s() const {
  return plan_.rotation_rate_rad_s > 0.0 ? plan_.rotation_rate_rad_s : options_.rotation_rate_rad_s;
}

void MotionPlanner::end_plan(MotionOutcome outcome, MotionFailure failure) {
  status_.outcome = outcome;
  status_.failure = failure;
  status_.mode = MotionMode::idle;
  status_.previous = PlanRecord{status_.plan_id, status_.planner_id, status_.kind, outcome,
                                failure,         last_time_ns_};
  ++status_.plans_ended;
}

void MotionPlanner::set_plan(const Plan& plan) {
  if (status_.outcome == MotionOutcome::active)
    end_plan(MotionOutcome::preempted, MotionFailure::none);
  status_.plan_id = plan.plan_id;
  status_.planner_id = plan.planner_id;
  status_.kind = plan.kind;
  status_.elapsed_s = 0.0;
  status_.remaining_m = 0.0;
  status_.yaw_error_rad = 0.0;
  status_.accumulated_rotation_rad = 0.0;
  status_.absolute_rotation_rad = 0.0;
  status_.blocked_ticks = 0;
  status_.recovery_stage = 0;
  status_.admissible_candidates = 0;
  status_.forward_candidates = 0;
  const MotionFailure failure = check_plan(plan);
  if (failure != MotionFailure::none) {
    end_plan(MotionOutcome::rejected, failure);
    return;
  }
  plan_.assign_from(plan);  // fits: check_plan bounded the path by the reserved capacity
  cumulative_m_.clear();
  double length_m = 0.0;
  for (std::size_t i = 0; i < plan_.path.size(); ++i) {
    if (i > 0) length_m += distance(plan_.path[i - 1], plan_.path[i]);
    cumulative_m_.push_back(length_m);
  }
  double timeout_s = plan_.timeout_s;
  if (!(timeout_s > 0.0)) {
    const double rate = plan_rate_rad_s();
    double rotation_time_s = 0.0;
    if (plan_.kind == PlanKind::rotate_full_turn)
      rotation_time_s = std::fabs(plan_.rotation_rad) / rate;
    if (plan_.kind == PlanKind::rotate_to_yaw ||
        (plan_.kind == PlanKind::follow_path && plan_.final_yaw_rad))
      rotation_time_s = kPi / rate;
    const double path_m = plan_.kind == PlanKind::follow_path ? length_m : 0.0;
    timeout_s = options_.timeout_base_s + path_m / options_.timeout_speed_m_s +
                options_.timeout_rotation_factor * rotation_time_s;
  }
  status_.timeout_s = timeout_s;
  status_.outcome = MotionOutcome::active;
  status_.failure = MotionFailure::none;
  status_.remaining_m = length_m;
  switch (plan_.kind) {
    case PlanKind::follow_path:
      status_.mode = MotionMode::following;
      break;
    case PlanKind::rotate_to_yaw:
    case PlanKind::rotate_full_turn:
      status_.mode = MotionMode::rotating;
      break;
    case PlanKind::stop:
      status_.mode = MotionMode::stopping;
      break;
  }
  plan_started_ = false;
  segment_index_ = 0;
  projection_s_m_ = 0.0;
  position_reached_ = false;
  turning_ = false;
  recovery_progress_s_m_ = 0.0;
}

void MotionPlanner::cancel() {
  if (status_.outcome == MotionOutcome::active)
    end_plan(MotionOutcome::cancelled, MotionFailure::none);
}

void MotionPlanner::track_rotation(const MotionInput& input, double dt_s) {
  if (!have_last_yaw_) {
    last_yaw_rad_ = input.pose.yaw;
    have_last_yaw_ = true;
    return;
  }
  double change_rad = wrap_angle(input.pose.yaw - last_yaw_rad_);
  // A jump larger than the base can turn in a tick is the estimator correcting itself.
  if (std::fabs(change_rad) > options_.yaw_jump_rad)
    change_rad = input.measured_velocity.angular_rad_s * dt_s;
  last_yaw_rad_ = input.pose.yaw;
  if (status_.outcome == MotionOutcome::active && plan_started_) {
    status_.accumulated_rotation_rad += change_rad;
    status_.absolute_rotation_rad += std::fabs(change_rad);
  }
}

void MotionPlanner::build_local_field(const MotionInput& input) {
  const int side = field_cells_;
  const double resolution = options_.local_resolution_m;
  const double half_m = 0.5 * side * resolution;
  field_origin_ = {input.pose.x - half_m, input.pose.y - half_m};
  std::fill(field_site_.begin(), field_site_.end(), -1);
  sites_.clear();
  scan_points_.clear();

  // One site per cell (the first one seen; scan before map so the live view wins): this bounds
  // the site count by the cell count, so the site buffer can never overflow.
  auto add_site = [this, side, resolution](Point2 point) {
    const double fx = std::floor((point.x - field_origin_.x) / resolution);
    const double fy = std::floor((point.y - field_origin_.y) / resolution);
    if (fx < 0.0 || fy < 0.0 || fx >= side || fy >= side) return;
    const std::size_t cell = static_cast<std::size_t>(fy) * static_cast<std::size_t>(side) +
                             static_cast<std::size_t>(fx);
    if (field_site_[cell] >= 0) return;
    if (!sites_.push_back(point)) return;
    field_site_[cell] = static_cast<std::int32_t>(sites_.size() - 1);
  };

  if (input.ranges_m != nullptr && input.scan_geometry != nullptr) {
    const ScanGeometry& geometry = *input.scan_geometry;
    const Pose2 scan_pose = input.scan_pose != nullptr ? *input.scan_pose : input.pose;
    const Pose2 to_base = input.pose.inverse();
    for (std::size_t beam = 0; beam < geometry.beam_count(); ++beam) {
      const double range = static_cast<double>(input.ranges_m[beam]);
      if (!finite(range) || !(range > 0.0)) continue;
      const double bearing = geometry.bearing_rad(beam);
      const CosSin direction = cos_sin(bearing);
      const Point2 in_base =
          geometry.mount().transform({range * direction.cos, range * direction.sin});
      const Point2 in_map = scan_pose.transform(in_base);
      scan_points_.push_back(to_base.transform(in_map));
      add_site(in_map);
    }
  }

  if (input.grid != nullptr && input.grid->cell_count() > 0) {
    const OccupancyGrid& grid = *input.grid;
    const CellIndex low = grid.cell_at(field_origin_);
    const CellIndex high =
        grid.cell_at({field_origin_.x + side * resolution, field_origin_.y + side * resolution});
    const int x0 = std::max(low.x, 0), y0 = std::max(low.y, 0);
    const int x1 = std::min(high.x, grid.width() - 1), y1 = std::min(high.y, grid.height() - 1);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        if (grid.state({x, y}) == CellState::occupied) add_site(grid.center_of({x, y}));
      }
    }
  }

  propagate_sites(field_site_, sites_);
  add_unobserved_sites(input);
  // The field is cleared, swept twice and filled from the window of grid cells.
  status_.work_units += 4 * static_cast<std::uint64_t>(side) * static_cast<std::uint64_t>(side);
}

void MotionPlanner::propagate_sites(FixedVector<std::int32_t>& field,
                                    const FixedVector<Point2>& sites) const {
  const int side = field_cells_;
  const double resolution = options_.local_resolution_m;
  // Nearest-site propagation (Danielsson-style two-pass sweep): each cell ends with (nearly) its
  // nearest site, and clearances are exact distances to that site, not chamfer approximations.
  auto centre = [this, resolution](int x, int y) {
    return Point2{field_origin_.x + (x + 0.5) * resolution,
                  field_origin_.y + (y + 0.5) * resolution};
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

void MotionPlanner::add_unobserved_sites(const MotionInput& input) {
  std::fill(unobserved_field_site_.begin(), unobserved_field_site_.end(), -1);
  unobserved_sites_.clear();
  if (options_.unobserved_margin_m < 0.0 || input.grid == nullptr || input.grid->cell_count() == 0)
    return;
  const OccupancyGrid& grid = *input.grid;
  const int side = field_cells_;
  const double resolution = options_.local_resolution_m;
  const double half_cell_m = 0.5 * grid.resolution_m();
  unobserved_half_cell_m_ = half_cell_m;
  const double footprint_m = limits_.radius_m + options_.unobserved_margin_m;
  // Only cells a rollout or the backoff can reach matter; farther ones would only cost work.
  const double reach_m =
      std::max(limits_.max_linear_m_s * options_.horizon_s, options_.backoff_distance_m) +
      footprint_m + 2.0 * half_cell_m;
  const Point2 position = input.pose.position();
  const CellIndex low = grid.cell_at({position.x - reach_m, position.y - reach_m});
  const CellIndex high = grid.cell_at({position.x + reach_m, position.y + reach_m});
  const int x0 = std::max(low.x, 0), y0 = std::max(low.y, 0);
  const int x1 = std::min(high.x, grid.width() - 1), y1 = std::min(high.y, grid.height() - 1);
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      if (grid.state({x, y}) != CellState::unknown) continue;
      const Point2 c = grid.center_of({x, y});
      const double dx = std::max(0.0, std::fabs(c.x - position.x) - half_cell_m);
      const double dy = std::max(0.0, std::fabs(c.y - position.y) - half_cell_m);
      const double square_m = sae::length(dx, dy);
      // Under the footprint now: the robot stands there, so it is free whatever the map says.
      if (square_m < footprint_m || square_m > reach_m) continue;
      if (scan_clears(input, c)) continue;
      const double fx = std::floor((c.x - field_origin_.x) / resolution);
      const double fy = std::floor((c.y - field_origin_.y) / resolution);
      if (fx < 0.0 || fy < 0.0 || fx >= side || fy >= side) continue;
      const std::size_t cell = static_cast<std::size_t>(fy) * static_cast<std::size_t>(side) +
                               static_cast<std::size_t>(fx);
      if (unobserved_field_site_[cell] >= 0) continue;
      if (!unobserved_sites_.push_back(c)) continue;
      unobserved_field_site_[cell] = static_cast<std::int32_t>(unobserved_sites_.size() - 1);
    }
  }
  propagate_sites(unobserved_field_site_, unobserved_sites_);
}

bool MotionPlanner::scan_clears(const MotionInput& input, Point2 point) const {
  // The live frame looks at the whole cell now: it lies inside the field of view, beyond the
  // sensor's blind near range, and every beam across its bearing span either returned beyond its
  // farthest corner or returned nothing (an obstacle within [min, max] range would have returned).
  // A cell any part of which is nearer than the minimum range is never cleared: an obstacle there
  // gives no return at all.
  if (input.ranges_m == nullptr || input.scan_geometry == nullptr) return false;
  const ScanGeometry& geometry = *input.scan_geometry;
  const std::size_t beams = geometry.beam_count();
  if (beams == 0) return false;
  const Pose2 scan_pose = input.scan_pose != nullptr ? *input.scan_pose : input.pose;
  const Pose2 sensor = scan_pose.compose(geometry.mount());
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
    const double range = static_cast<double>(input.ranges_m[beam]);
    if (!finite(range) || range < 0.0) return false;
    if (range > 0.0 && !(range > far_m)) return false;
  }
  return true;
}

double MotionPlanner::nearest_site_m(const FixedVector<std::int32_t>& field,
                                     const FixedVector<Point2>& sites, Point2 point,
                                     double half_cell_m) const {
  const double far_m = 0.5 * options_.local_window_m;
  if (field_cells_ <= 0 || sites.empty()) return far_m;
  const double resolution = options_.local_resolution_m;
  const double fx = std::floor((point.x - field_origin_.x) / resolution);
  const double fy = std::floor((point.y - field_origin_.y) / resolution);
  if (!(fx >= 0.0 && fy >= 0.0 && fx < field_cells_ && fy < field_cells_)) return far_m;
  const int cx = static_cast<int>(fx), cy = static_cast<int>(fy);
  // The sweep leaves each cell a site that is nearest for its centre, not for every point of the
  // cell, and sparse sites make the propagation miss now and then; the 3 x 3 neighbourhood cuts
  // both errors to well under a centimetre near obstacles at nine lookups.
  double best_d2 = kInfinity;
  for (int y = std::max(cy - 1, 0); y <= std::min(cy + 1, field_cells_ - 1); ++y) {
    for (int x = std::max(cx - 1, 0); x <= std::min(cx + 1, field_cells_ - 1); ++x) {
      const std::int32_t site =
          field[static_cast<std::size_t>(y) * static_cast<std::size_t>(field_cells_) +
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

double MotionPlanner::clearance_at(Point2 point) const {
  return nearest_site_m(field_site_, sites_, point, 0.0);
}

double MotionPlanner::unobserved_clearance_at(Point2 point) const {
  return nearest_site_m(unobserved_field_site_, unobserved_sites_, point, unobserved_half_cell_m_);
}

bool MotionPlanner::footprint_unobserved(Point2 centre) const {
  if (unobserved_sites_.empty()) return false;
  return unobserved_clearance_at(centre) < limits_.radius_m + options_.unobserved_margin_m;
}

void MotionPlanner::update_path_projection(Point2 position) {
  const std::size_t n = plan_.path.size();
  if (n < 2) {
    segment_index_ = 0;
    projection_s_m_ = 0.0;
    return;
  }
  // A window around the last projection keeps self-crossing paths from jumping ahead; the small
  // backward allowance lets the projection follow a backing-off robot.
  const double back_s = projection_s_m_ - 0.5 * options_.lookahead_m;
  const double ahead_s = projection_s_m_ + options_.projection_search_m;
  std::size_t first = std::min(segment_index_, n - 2);
  while (first > 0 && cumulative_m_[first] > back_s) --first;
  double best_d = kInfinity;
  std::size_t best_segment = first;
  double best_s = projection_s_m_;
  for (std::size_t seg = first; seg + 1 < n; ++seg) {
    if (cumulative_m_[seg] > ahead_s) break;
    const Point2 a = plan_.path[seg], b = plan_.path[seg + 1];
    const double length = cumulative_m_[seg + 1] - cumulative_m_[seg];
    double t = 0.0;
    if (length > 1e-9)
      t = clamp(
          ((position.x - a.x) * (b.x - a.x) + (position.y - a.y) * (b.y - a.y)) / (length * length),
          0.0, 1.0);
    const double d =
        sae::length(position.x - (a.x + t * (b.x - a.x)), position.y - (a.y + t * (b.y - a.y)));
    if (d < best_d) {
      best_d = d;
      best_segment = seg;
      best_s = cumulative_m_[seg] + t * length;
    }
  }
  segment_index_ = best_segment;
  projection_s_m_ = best_s;
}

Point2 MotionPlanner::point_at_arc_length(double s_m) const {
  const std::size_t n = plan_.path.size();
  if (n < 2) return plan_.path[0];
  std::size_t seg = std::min(segment_index_, n - 2);
  while (seg + 2 < n && cumulative_m_[seg + 1] < s_m) ++seg;
  const double length = cumulative_m_[seg + 1] - cumulative_m_[seg];
  const double t = length > 1e-9 ? clamp((s_m - cumulative_m_[seg]) / length, 0.0, 1.0) : 1.0;
  const Point2 a = plan_.path[seg], b = plan_.path[seg + 1];
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)};
}

double MotionPlanner::distance_to_path_near(Point2 point, double s_until_m) const {
  const std::size_t n = plan_.path.size();
  if (n < 2) return distance(point, plan_.path[0]);
  double best = kInfinity;
  for (std::size_t seg = std::min(segment_index_, n - 2); seg + 1 < n; ++seg) {
    best = std::min(best, point_segment_distance(point, plan_.path[seg], plan_.path[seg + 1]));
    if (cumulative_m_[seg + 1] >= s_until_m) break;
  }
  return best;
}

hal::VelocityCommand MotionPlanner::brake(const MotionInput& input) const {
  const double dv = limits_.linear_accel_m_s2 * dt_window_s_;
  const double dw = limits_.angular_accel_rad_s2 * dt_window_s_;
  return {approach(input.measured_velocity.linear_m_s, 0.0, dv),
          approach(input.measured_velocity.angular_rad_s, 0.0, dw)};
}

hal::VelocityCommand MotionPlanner::turn_in_place(const MotionInput& input, double error_rad,
                                                  double rate_rad_s) const {
  const double rate = std::min(rate_rad_s, limits_.max_angular_rad_s);
  // Decelerating profile: sqrt(a * e) stops within half the remaining angle, e / period lands on
  // the target in one tick instead of overshooting it.
  const double magnitude =
      std::min({rate, std::sqrt(limits_.angular_accel_rad_s2 * std::fabs(error_rad)),
                std::fabs(error_rad) / options_.control_period_s});
  const double target = error_rad >= 0.0 ? magnitude : -magnitude;
  hal::VelocityCommand command = brake(input);
  command.angular_rad_s = approach(input.measured_velocity.angular_rad_s, target,
                                   limits_.angular_accel_rad_s2 * dt_window_s_);
  return command;
}

bool MotionPlanner::reverse_is_clear(const Pose2& pose) const {
  // The depth camera looks forward; what is behind is known only from the map snapshot.
  const double needed_m = limits_.radius_m + options_.safety_margin_m;
  const double step_m = 0.5 * options_.local_resolution_m;
  for (double s = step_m; s <= options_.backoff_distance_m + 1e-9; s += step_m) {
    const Point2 p = pose.transform({-s, 0.0});
    if (clearance_at(p) < needed_m || footprint_unobserved(p)) return false;
  }
  return true;
}

hal::VelocityCommand MotionPlanner::dynamic_window(const MotionInput& input, Point2 carrot,
                                                   double speed_cap_m_s, bool path_obstructed) {
  const double v0 = input.measured_velocity.linear_m_s;
  const double w0 = input.measured_velocity.angular_rad_s;
  const double linear_accel = limits_.linear_accel_m_s2;
  const double angular_accel = limits_.angular_accel_rad_s2;
  // Targets are sampled over what the base can reach within window_s, not within one tick: a
  // one-tick window only offers arcs that barely bend, so the planner never commits to a swerve.
  // Each candidate is rolled out with the acceleration ramp toward its target, and the command
  // is that ramp's first step, so the per-tick acceleration limit holds by construction.
  Window window;
  window.linear_lo = std::max(0.0, v0 - linear_accel * options_.window_s);
  window.linear_hi = std::min(speed_cap_m_s, v0 + linear_accel * options_.window_s);
  if (window.linear_hi < window.linear_lo) window.linear_hi = window.linear_lo;
  window.angular_lo = std::max(-limits_.max_angular_rad_s, w0 - angular_accel * options_.window_s);
  window.angular_hi = std::min(limits_.max_angular_rad_s, w0 + angular_accel * options_.window_s);
  if (window.angular_hi < window.angular_lo) window.angular_lo = window.angular_hi;

  const Pose2 pose = input.pose;
  const double inflated_m = limits_.radius_m + options_.safety_margin_m;
  // Inside the inflation already (a wall drawn close by the map, a person stepping near): accept
  // rollouts that get no closer, so the robot can leave instead of freezing.
  const double threshold_m = std::min(inflated_m, clearance_at(pose.position()) - 1e-3);
  const int steps =
      std::max(1, static_cast<int>(std::lround(options_.horizon_s / options_.sim_step_s)));
  const double step_s = options_.sim_step_s;
  const double carrot_s = std::min(cumulative_m_.back(), projection_s_m_ + options_.lookahead_m);
  const double max_speed = std::max(limits_.max_linear_m_s, 1e-9);
  // An obstructed path must not pull the robot back into the obstacle it is going around.
  const double path_weight = path_obstructed ? 0.0 : options_.weight_path_m;

  std::size_t admissible = 0, forward = 0, unobserved_stops = 0;
  double best_cost = kInfinity;
  best_target_linear_m_s_ = 0.0;
  hal::VelocityCommand best = brake(input);
  const int nv = options_.linear_samples, nw = options_.angular_samples;
  status_.work_units += static_cast<std::uint64_t>(nv) * static_cast<std::uint64_t>(nw) *
                        static_cast<std::uint64_t>(steps);
  for (int i = 0; i < nv; ++i) {
    const double v_target = window.linear_lo + (window.linear_hi - window.linear_lo) * i / (nv - 1);
    for (int j = 0; j < nw; ++j) {
      const double w_target =
          window.angular_lo + (window.angular_hi - window.angular_lo) * j / (nw - 1);
      const hal::VelocityCommand command{approach(v0, v_target, linear_accel * dt_window_s_),
                                         approach(w0, w_target, angular_accel * dt_window_s_)};
      double x = pose.x, y = pose.y, yaw = pose.yaw;
      double v = v0, w = w0;
      double end_x = x, end_y = y, end_yaw = yaw;
      double min_clearance = kInfinity;
      double travelled_m = 0.0;
      int free_steps = 0;
      bool collided = false;
      for (int k = 1; k <= steps; ++k) {
        if (k == 1) {
          v = command.linear_m_s;
          w = command.angular_rad_s;
        } else {
          v = approach(v, v_target, linear_accel * step_s);
          w = approach(w, w_target, angular_accel * step_s);
        }
        if (std::fabs(w) > 1e-9) {
          const double next_yaw = yaw + w * step_s;
          const CosSin next = cos_sin(next_yaw), now = cos_sin(yaw);
          x += v / w * (next.sin - now.sin);
          y -= v / w * (next.cos - now.cos);
          yaw = next_yaw;
        } else {
          const CosSin heading = cos_sin(yaw);
          x += v * step_s * heading.cos;
          y += v * step_s * heading.sin;
        }
        const double c = clearance_at({x, y});
        if (c < threshold_m) {
          collided = true;
          break;
        }
        if (footprint_unobserved({x, y})) {
          collided = true;
          ++unobserved_stops;
          break;
        }
        travelled_m += std::fabs(v) * step_s;
        min_clearance = std::min(min_clearance, c);
        free_steps = k;
        end_x = x;
        end_y = y;
        end_yaw = yaw;
      }
      if (free_steps == 0) continue;
      // Dynamic-window admissibility: from the commanded speed the robot must be able to stop
      // before the rollout's first contact with the inflated footprint.
      const double v1 = std::max(0.0, command.linear_m_s);
      if (collided && v1 * v1 / (2.0 * linear_accel) > travelled_m) continue;
      ++admissible;
      if (v_target >= options_.blocked_speed_m_s) ++forward;

      const Point2 end{end_x, end_y};
      const double to_carrot_m = distance(end, carrot);
      double heading_error = 0.0;
      if (to_carrot_m > 0.1)
        heading_error =
            std::fabs(wrap_angle(sae::atan2(carrot.y - end.y, carrot.x - end.x) - end_yaw));
      const double excess_m = min_clearance - inflated_m;
      const double clearance_penalty = std::max(0.0, 1.0 - excess_m / options_.clearance_cap_m);
      const double blocked_fraction = 1.0 - static_cast<double>(free_steps) / steps;
      double cost = options_.weight_carrot_m * to_carrot_m +
                    options_.weight_heading_rad * heading_error +
                    options_.weight_clearance * clearance_penalty +
                    options_.weight_obstacle_ahead * blocked_fraction -
                    options_.weight_speed * v_target / max_speed;
      if (path_weight > 0.0) cost += path_weight * distance_to_path_near(end, carrot_s);
      if (cost < best_cost) {
        best_cost = cost;
        best = command;
        best_target_linear_m_s_ = v_target;
      }
    }
  }
  status_.admissible_candidates = admissible;
  status_.forward_candidates = forward;
  status_.unobserved_stops = unobserved_stops;
  return best;
}

Point2 MotionPlanner::detour_carrot(Point2 position, Point2 carrot, double carrot_s, double total_m,
                                    double inflated_m) const {
  // An obstacle on the path between the robot and the carrot (typically one only the live scan
  // or a fresh snapshot shows: the global planner routed through free space). The carrot moves
  // along the path normal to the smallest offset that is clear and reachable in a straight line,
  // so the rollouts swerve early instead of stopping nose-on. Left before right at equal
  // offsets keeps the choice deterministic.
  const double step_m = 2.0 * options_.local_resolution_m;
  const double wanted_m = inflated_m + 0.5 * options_.clearance_cap_m;
  const double line_threshold_m = std::min(inflated_m, clearance_at(position) - 1e-3);
  auto line_is_clear = [this, position, line_threshold_m](Point2 target) {
    const double length = distance(position, target);
    const double sample_m = options_.local_resolution_m;
    // Beyond the local field (a square of local_window_m centred on the robot) clearance_at
    // reports far_m, which no threshold reaches: stopping at local_window_m changes no answer
    // and keeps a far target from costing a sample per resolution step of its distance.
    const double reach_m = std::min(length, options_.local_window_m);
    for (double d = sample_m; d < reach_m; d += sample_m) {
      const double t = d / length;
      const Point2 p{position.x + t * (target.x - position.x),
                     position.y + t * (target.y - position.y)};
      if (clearance_at(p) < line_threshold_m) return false;
    }
    return true;
  };
  const Point2 ahead = point_at_arc_length(std::min(total_m, carrot_s + step_m));
  const Point2 behind = point_at_arc_length(std::max(0.0, carrot_s - step_m));
  const double tx = ahead.x - behind.x, ty = ahead.y - behind.y;
  const double norm = sae::length(tx, ty);
  // The carrot itself, if the straight way there is open (the path only bends around something).
  if (clearance_at(carrot) >= inflated_m && line_is_clear(carrot)) return carrot;
  if (options_.detour_max_m > 0.0 && norm > 1e-9) {
    const Point2 normal{-ty / norm, tx / norm};
    for (double offset = step_m; offset <= options_.detour_max_m + 1e-9; offset += step_m) {
      for (const double side : {1.0, -1.0}) {
        const Point2 candidate{carrot.x + side * offset * normal.x,
                               carrot.y + side * offset * normal.y};
        if (clearance_at(candidate) >= wanted_m && line_is_clear(candidate)) return candidate;
      }
    }
  }
  // No way beside it: aim at the first free point behind it. The step count is capped as well
  // as the arc length: far from the origin an arc length may be too large for a step to move it.
  const int search_steps =
      static_cast<int>(options_.carrot_search_m / options_.local_resolution_m) + 2;
  int step = 0;
  for (double s = carrot_s + options_.local_resolution_m;
       s <= std::min(total_m, carrot_s + options_.carrot_search_m) && step < search_steps;
       s += options_.local_resolution_m, ++step) {
    const Point2 candidate = point_at_arc_length(s);
    if (clearance_at(candidate) >= inflated_m) return candidate;
  }
  return carrot;
}

hal::VelocityCommand MotionPlanner::follow_path(const MotionInput& input) {
  const Point2 position = input.pose.position();
  update_path_projection(position);
  const double total_m = cumulative_m_.back();
  const double remaining_m = std::max(0.0, total_m - projection_s_m_);
  status_.remaining_m = remaining_m;
  const Point2 goal = plan_.path.back();

  if (!position_reached_ && distance(position, goal) <= plan_.position_tolerance_m &&
      remaining_m <= plan_.position_tolerance_m + options_.lookahead_m)
    position_reached_ = true;
  if (position_reached_) {
    status_.remaining_m = 0.0;
    if (!plan_.final_yaw_rad) {
      end_plan(MotionOutcome::reached, MotionFailure::none);
      return brake(input);
    }
    const double error = wrap_angle(*plan_.final_yaw_rad - input.pose.yaw);
    status_.yaw_error_rad = error;
    if (std::fabs(error) <= plan_.yaw_tolerance_rad) {
      end_plan(MotionOutcome::reached, MotionFailure::none);
      return brake(input);
    }
    status_.mode = MotionMode::final_rotation;
    return turn_in_place(input, error, plan_rate_rad_s());
  }

  if (status_.mode == MotionMode::recovery_rotation) {
    const double turned = status_.accumulated_rotation_rad - recovery_start_rotation_rad_;
    const double rest = options_.recovery_rotation_rad - turned;
    if (rest > plan_.yaw_tolerance_rad) return turn_in_place(input, rest, plan_rate_rad_s());
    status_.mode = MotionMode::following;
    status_.blocked_ticks = 0;
  }
  if (status_.mode == MotionMode::recovery_backoff) {
    const double moved = distance(position, backoff_start_.position());
    if (moved < options_.backoff_distance_m && reverse_is_clear(input.pose)) {
      const double dv = limits_.linear_accel_m_s2 * dt_window_s_;
      hal::VelocityCommand command = brake(input);
      command.linear_m_s =
          approach(input.measured_velocity.linear_m_s, -options_.backoff_speed_m_s, dv);
      return command;
    }
    status_.mode = MotionMode::following;
    status_.blocked_ticks = 0;
  }
  if (status_.recovery_stage > 0 &&
      projection_s_m_ - recovery_progress_s_m_ >= options_.recovery_reset_distance_m)
    status_.recovery_stage = 0;

  const double carrot_s = std::min(total_m, projection_s_m_ + options_.lookahead_m);
  Point2 carrot = point_at_arc_length(carrot_s);
  // An obstacle the scan or snapshot shows on the path before the carrot: aim beside or past it
  // instead of at it (detour_carrot).
  bool path_obstructed = false;
  const double inflated_m = limits_.radius_m + options_.safety_margin_m;
  // Counted as well as measured: an arc length too large for one step to change (a plan far
  // from the origin) must not turn this scan into an endless loop (a fuzzer found one).
  const int obstruction_steps =
      static_cast<int>(options_.lookahead_m / options_.local_resolution_m) + 2;
  int obstruction_step = 0;
  for (double s = projection_s_m_; s <= carrot_s + 1e-9 && obstruction_step < obstruction_steps;
       s += options_.local_resolution_m, ++obstruction_step) {
    if (clearance_at(point_at_arc_length(s)) < inflated_m) {
      path_obstructed = true;
      break;
    }
  }
  if (path_obstructed) carrot = detour_carrot(position, carrot, carrot_s, total_m, inflated_m);
  double heading_error = 0.0;
  if (distance(position, carrot) > 1e-6)
    heading_error =
        wrap_angle(sae::atan2(carrot.y - position.y, carrot.x - position.x) - input.pose.yaw);
  status_.yaw_error_rad = heading_error;
  if (turning_ && std::fabs(heading_error) < options_.rotate_in_place_exit_rad) turning_ = false;
  if (!turning_ && std::fabs(heading_error) > options_.rotate_in_place_enter_rad) turning_ = true;
  if (turning_) {
    status_.mode = MotionMode::turning_to_path;
    status_.blocked_ticks = 0;
    return turn_in_place(input, heading_error, plan_rate_rad_s());
  }

  status_.mode = MotionMode::following;
  double speed_cap = limits_.max_linear_m_s;
  if (options_.slowdown_distance_m > 0.0)
    speed_cap = std::max(
        options_.min_approach_speed_m_s,
        limits_.max_linear_m_s * std::min(1.0, remaining_m / options_.slowdown_distance_m));
  speed_cap = std::min(speed_cap, limits_.max_linear_m_s);
  const hal::VelocityCommand command = dynamic_window(input, carrot, speed_cap, path_obstructed);
  // Blocked: nothing admissible moves forward, or the best choice, while facing the carrot, is
  // to stand (every forward rollout runs into something soon).
  const bool blocked = status_.forward_candidates == 0 ||
                       (best_target_linear_m_s_ < options_.blocked_speed_m_s &&
                        std::fabs(heading_error) < options_.rotate_in_place_exit_rad);
  if (blocked)
    ++status_.blocked_ticks;
  else
    status_.blocked_ticks = 0;
  if (status_.blocked_ticks < options_.blocked_ticks_before_recovery) return command;

  // Blocked: first a short turn (a narrow field of view may just not see the way), then backing
  // off (room to manoeuvre), then give up.
  status_.blocked_ticks = 0;
  if (status_.recovery_stage < 1 && options_.recovery_rotation_rad > 0.0) {
    status_.recovery_stage = 1;
    status_.mode = MotionMode::recovery_rotation;
    recovery_start_rotation_rad_ = status_.accumulated_rotation_rad;
    recovery_progress_s_m_ = projection_s_m_;
    return turn_in_place(input, options_.recovery_rotation_rad, plan_rate_rad_s());
  }
  if (status_.recovery_stage < 2 && options_.backoff_distance_m > 0.0 &&
      reverse_is_clear(input.pose)) {
    status_.recovery_stage = 2;
    status_.mode = MotionMode::recovery_backoff;
    backoff_start_ = input.pose;
    recovery_progress_s_m_ = projection_s_m_;
    hal::VelocityCommand reverse = brake(input);
    reverse.linear_m_s = approach(input.measured_velocity.linear_m_s, -options_.backoff_speed_m_s,
                                  limits_.linear_accel_m_s2 * dt_window_s_);
    return reverse;
  }
  end_plan(MotionOutcome::failed_blocked, MotionFailure::no_admissible_trajectory);
  return brake(input);
}

hal::VelocityCommand MotionPlanner::guard(const MotionInput& input, hal::VelocityCommand command) {
  command.linear_m_s = clamp(command.linear_m_s, -limits_.max_linear_m_s, limits_.max_linear_m_s);
  command.angular_rad_s =
      clamp(command.angular_rad_s, -limits_.max_angular_rad_s, limits_.max_angular_rad_s);
  const double v = command.linear_m_s;
  if (!(v > 0.0) || scan_points_.empty()) return command;
  // Distance to stop from v: one tick of reaction plus braking at the linear acceleration limit.
  const double reaction_s = options_.control_period_s;
  const double accel = limits_.linear_accel_m_s2;
  const double stopping_m = v * reaction_s + v * v / (2.0 * accel);
  const double contact_m = limits_.radius_m + options_.stop_margin_m;
  const double curvature = command.angular_rad_s / v;
  const double step_m = 0.5 * options_.local_resolution_m;
  double free_m = stopping_m;
  for (double s = std::min(step_m, stopping_m);; s = std::min(s + step_m, stopping_m)) {
    Point2 p{s, 0.0};
    if (std::fabs(curvature) > 1e-9) {
      const CosSin turned = cos_sin(curvature * s);
      p = {turned.sin / curvature, (1.0 - turned.cos) / curvature};
    }
    bool hit = false;
    for (const Point2& q : scan_points_) {
      const double d2 = squared_distance(p, q);
      // Only obstacles the motion closes in on count: a wall beside or behind the robot that is
      // already within the margin must not freeze it.
      if (d2 < contact_m * contact_m && d2 < q.x * q.x + q.y * q.y) {
        hit = true;
        break;
      }
    }
    if (hit) {
      free_m = std::max(0.0, s - step_m);
      break;
    }
    if (s >= stopping_m) break;
  }
  if (free_m >= stopping_m) return command;
  // Largest speed whose stopping distance fits: v * T + v^2 / (2 a) = free.
  const double safe_v = std::max(
      0.0, accel * (-reaction_s + std::sqrt(reaction_s * reaction_s + 2.0 * free_m / accel)));
  if (safe_v < v) {
    const double slowest_allowed = input.measured_velocity.linear_m_s - accel * dt_window_s_;
    if (safe_v < slowest_allowed - 1e-12) ++status_.emergency_stops;
    command.linear_m_s = safe_v;
  }
  return command;
}

bool MotionPlanner::check_progress() {
  const double remaining = status_.remaining_m;
  if (remaining < best_remaining_m_) best_remaining_m_ = remaining;
  if (progress_best_remaining_m_ - best_remaining_m_ >= options_.progress_distance_m ||
      status_.absolute_rotation_rad - progress_rotation_at_start_rad_ >=
          options_.progress_rotation_rad) {
    progress_window_start_ns_ = last_time_ns_;
    progress_best_remaining_m_ = best_remaining_m_;
    progress_rotation_at_start_rad_ = status_.absolute_rotation_rad;
    return true;
  }
  // Integer nanoseconds: a window of exactly 15 s must not end early by a rounding of 1e-9.
  return last_time_ns_ - progress_window_start_ns_ <= hal::from_seconds(options_.progress_window_s);
}

void MotionPlanner::hold_clock(hal::TimeNs held_ns) {
  if (!plan_started_ || held_ns <= 0) return;
  plan_start_ns_ += held_ns;
  progress_window_start_ns_ += held_ns;
}

void MotionPlanner::start_plan_clock(const MotionInput& input) {
  plan_started_ = true;
  plan_start_ns_ = input.now_ns;
  progress_window_start_ns_ = input.now_ns;
  best_remaining_m_ = status_.remaining_m;
  progress_best_remaining_m_ = status_.remaining_m;
  progress_rotation_at_start_rad_ = 0.0;
}

hal::VelocityCommand MotionPlanner::update(const MotionInput& input) {
  ++status_.ticks;
  const hal::BaseLimits& l = input.limits;
  bool valid = reserved_ && finite(input.pose.x) && finite(input.pose.y) &&
               finite(input.pose.yaw) && finite(input.measured_velocity.linear_m_s) &&
               finite(input.measured_velocity.angular_rad_s) && finite(l.max_linear_m_s) &&
               l.max_linear_m_s > 0.0 && finite(l.max_angular_rad_s) && l.max_angular_rad_s > 0.0 &&
               finite(l.max_linear_accel_m_s2) && l.max_linear_accel_m_s2 > 0.0 &&
               finite(l.max_angular_accel_rad_s2) && l.max_angular_accel_rad_s2 > 0.0 &&
               finite(l.footprint_radius_m) && l.footprint_radius_m >= 0.0 &&
               !(have_last_time_ && input.now_ns < last_time_ns_);
  if (valid && input.ranges_m != nullptr && input.scan_geometry != nullptr)
    valid = input.scan_geometry->beam_count() <= options_.max_scan_beams;
  if (valid && input.scan_pose != nullptr)
    valid =
        finite(input.scan_pose->x) && finite(input.scan_pose->y) && finite(input.scan_pose->yaw);
  if (!valid) {
    // Nothing trustworthy to plan with: stand still. The plan's clocks keep running on the next
    // valid tick, so a persistent fault ends it by timeout or no progress.
    ++status_.invalid_input_ticks;
    return {0.0, 0.0};
  }

  double dt_s = options_.control_period_s;
  if (have_last_time_ && input.now_ns > last_time_ns_)
    dt_s = std::min(hal::to_seconds(input.now_ns - last_time_ns_), options_.control_period_s);
  last_time_ns_ = input.now_ns;
  have_last_time_ = true;
  dt_window_s_ = dt_s;
  limits_.max_linear_m_s = std::min(options_.max_linear_m_s, l.max_linear_m_s);
  limits_.max_angular_rad_s = std::min(options_.max_angular_rad_s, l.max_angular_rad_s);
  limits_.linear_accel_m_s2 = l.max_linear_accel_m_s2;
  limits_.angular_accel_rad_s2 = l.max_angular_accel_rad_s2;
  limits_.radius_m =
      l.footprint_radius_m > 0.0 ? l.footprint_radius_m : options_.footprint_radius_m;

  track_rotation(input, dt_s);
  build_local_field(input);

  if (status_.outcome != MotionOutcome::active) {
    status_.mode = MotionMode::idle;
    return guard(input, brake(input));
  }
  if (!plan_started_) start_plan_clock(input);
  status_.elapsed_s = hal::to_seconds(input.now_ns - plan_start_ns_);

  hal::VelocityCommand command;
  switch (plan_.kind) {
    case PlanKind::follow_path:
      command = follow_path(input);
      break;
    case PlanKind::rotate_to_yaw: {
      const double error = wrap_angle(*plan_.final_yaw_rad - input.pose.yaw);
      status_.yaw_error_rad = error;
      if (std::fabs(error) <= plan_.yaw_tolerance_rad) {
        end_plan(MotionOutcome::reached, MotionFailure::none);
        command = brake(input);
      } else {
        command = turn_in_place(input, error, plan_rate_rad_s());
      }
      break;
    }
    case PlanKind::rotate_full_turn: {
      const double rest = plan_.rotation_rad - status_.accumulated_rotation_rad;
      status_.yaw_error_rad = rest;
      if (std::fabs(rest) <= plan_.yaw_tolerance_rad) {
        end_plan(MotionOutcome::reached, MotionFailure::none);
        command = brake(input);
      } else {
        command = turn_in_place(input, rest, plan_rate_rad_s());
      }
      break;
    }
    case PlanKind::stop:
      command = brake(input);
      if (std::fabs(input.measured_velocity.linear_m_s) <= options_.stopped_linear_m_s &&
          std::fabs(input.measured_velocity.angular_rad_s) <= options_.stopped_angular_rad_s)
        end_plan(MotionOutcome::reached, MotionFailure::none);
      break;
  }

  if (status_.outcome == MotionOutcome::active) {
    if (input.now_ns - plan_start_ns_ > timeout_ns(status_.timeout_s)) {
      end_plan(MotionOutcome::failed_timeout, MotionFailure::timeout);
      command = brake(input);
    } else if (plan_.kind != PlanKind::stop && !check_progress()) {
      end_plan(MotionOutcome::failed_no_progress, MotionFailure::no_progress);
      command = brake(input);
    }
  }
  return guard(input, command);
}

}  // namespace sae::algos
