// The plan lifecycle: options reserved, plans checked, started, preempted, cancelled and ended,
// their clocks (timeout, progress window, hold) and the tick that runs them.
#include "algos/motion/motion_planner.hpp"

#include <algorithm>
#include <cmath>

#include "algos/motion/motion_math.hpp"
#include "hal/support/deterministic_math.hpp"
#include "hal/support/enum_name.hpp"

namespace sae::algos {

namespace {

// Waypoints farther than this from the map origin are refused (invalid_plan_value): a home's
// map spans tens of metres, and at 1e6 m a 5 cm step still moves a double (its spacing there is
// 1e-10 m), so no arc-length loop can stall on a step too small to count.
constexpr double kMaxWaypointCoordinateM = 1.0e6;

// A plan's time budget in nanoseconds, saturated: a finite but absurd timeout (7e141 s given, or
// the automatic one of a 1e300 rad turn) must read as "very long"; hal::from_seconds() casts it
// to int64, which is undefined behaviour beyond 292 years (found by fuzz_motion_planner).
hal::TimeNs timeout_ns(double timeout_s) {
  constexpr double kMaxSeconds = 9.2e9;  // 292 years, inside int64 nanoseconds
  return timeout_s >= kMaxSeconds ? std::numeric_limits<hal::TimeNs>::max()
                                  : hal::from_seconds(timeout_s);
}

}  // namespace

using namespace motion_detail;

const char* to_string(MotionOutcome outcome) {
  return enum_name(outcome,
                   {"idle", "active", "reached", "failed_blocked", "failed_timeout",
                    "failed_no_progress", "preempted", "cancelled", "rejected"},
                   "unknown");
}

const char* to_string(MotionFailure failure) {
  return enum_name(failure,
                   {"none", "no_admissible_trajectory", "timeout", "no_progress", "empty_path",
                    "path_capacity_exceeded", "invalid_plan_value", "not_reserved"},
                   "unknown");
}

const char* to_string(MotionMode mode) {
  return enum_name(mode,
                   {"idle", "following", "turning_to_path", "final_rotation", "rotating",
                    "stopping", "recovery_rotation", "recovery_backoff"},
                   "unknown");
}

std::size_t MotionPlanner::bytes_required(const MotionOptions& options) {
  return Plan::bytes_required(options.path_capacity) +
         FixedVector<double>::bytes_for(options.path_capacity) +
         LocalClearanceField::bytes_required(options.local_window_m, options.local_resolution_m,
                                             options.max_scan_beams);
}

std::uint64_t MotionPlanner::max_work_units_per_update() const {
  const int steps =
      std::max(1, static_cast<int>(std::lround(options_.horizon_s / options_.sim_step_s)));
  return field_.work_units_per_build() + static_cast<std::uint64_t>(options_.linear_samples) *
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
  field_.reserve(options.local_window_m, options.local_resolution_m, options.max_scan_beams);
  status_ = MotionStatus{};
  have_last_time_ = false;
  have_last_yaw_ = false;
  plan_started_ = false;
  reserved_ = true;
  return Status::ok();
}

void MotionPlanner::build_local_field(const MotionInput& input) {
  LiveScan scan;
  if (input.ranges_m != nullptr && input.scan_geometry != nullptr) {
    scan.ranges_m = input.ranges_m;
    scan.geometry = input.scan_geometry;
  }
  scan.pose = input.scan_pose != nullptr ? *input.scan_pose : input.pose;
  field_.build_obstacles(input.pose, scan, input.grid);
  field_.build_unobserved(
      !(options_.unobserved_margin_m < 0.0), input.pose.position(), scan, input.grid,
      limits_.footprint_radius_m + options_.unobserved_margin_m,
      std::max(limits_.max_linear_m_s * options_.horizon_s, options_.backoff_distance_m));
  status_.work_units += field_.work_units_per_build();
}

double MotionPlanner::clearance_at(Point2 point) const { return field_.clearance_at(point); }

double MotionPlanner::unobserved_clearance_at(Point2 point) const {
  return field_.unobserved_clearance_at(point);
}

bool MotionPlanner::footprint_unobserved(Point2 centre) const {
  if (!field_.has_unobserved()) return false;
  return field_.unobserved_clearance_at(centre) <
         limits_.footprint_radius_m + options_.unobserved_margin_m;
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
  // The counters, the last ended plan and the last tick's unobserved stops carry on.
  static_cast<PlanProgress&>(status_) = PlanProgress{};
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
  limits_ = l;
  limits_.max_linear_m_s = std::min(options_.max_linear_m_s, l.max_linear_m_s);
  limits_.max_angular_rad_s = std::min(options_.max_angular_rad_s, l.max_angular_rad_s);
  if (!(l.footprint_radius_m > 0.0)) limits_.footprint_radius_m = options_.footprint_radius_m;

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
    case PlanKind::rotate_to_yaw:
    case PlanKind::rotate_full_turn: {
      // What is left to turn: to the final yaw, or of the full turn since the plan started.
      const double rest = plan_.kind == PlanKind::rotate_to_yaw
                              ? wrap_angle(*plan_.final_yaw_rad - input.pose.yaw)
                              : plan_.rotation_rad - status_.accumulated_rotation_rad;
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
