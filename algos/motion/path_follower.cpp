// Path following: the projection of the robot onto the path, the carrot ahead of it and its
// detour around an obstacle, and the follow_path state (final turn, turning toward the path,
// blocked recovery). The commands themselves come from dynamic_window.cpp.
#include <algorithm>
#include <cmath>

#include "algos/motion/motion_math.hpp"
#include "algos/motion/motion_planner.hpp"
#include "hal/support/deterministic_math.hpp"

namespace sae::algos {

using namespace motion_detail;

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
      const double dv = limits_.max_linear_accel_m_s2 * dt_window_s_;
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
  const double inflated_m = limits_.footprint_radius_m + options_.safety_margin_m;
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
                                  limits_.max_linear_accel_m_s2 * dt_window_s_);
    return reverse;
  }
  end_plan(MotionOutcome::failed_blocked, MotionFailure::no_admissible_trajectory);
  return brake(input);
}

}  // namespace sae::algos
