// The velocity commands: braking, in-place turns, the dynamic-window search over rollouts, the
// backoff check and the collision guard on the live scan.
#include <algorithm>
#include <cmath>

#include "algos/motion/motion_math.hpp"
#include "algos/motion/motion_planner.hpp"
#include "hal/support/deterministic_math.hpp"

namespace sae::algos {

using namespace motion_detail;

hal::VelocityCommand MotionPlanner::brake(const MotionInput& input) const {
  const double dv = limits_.max_linear_accel_m_s2 * dt_window_s_;
  const double dw = limits_.max_angular_accel_rad_s2 * dt_window_s_;
  return {approach(input.measured_velocity.linear_m_s, 0.0, dv),
          approach(input.measured_velocity.angular_rad_s, 0.0, dw)};
}

hal::VelocityCommand MotionPlanner::turn_in_place(const MotionInput& input, double error_rad,
                                                  double rate_rad_s) const {
  const double rate = std::min(rate_rad_s, limits_.max_angular_rad_s);
  // Decelerating profile: sqrt(a * e) stops within half the remaining angle, e / period lands on
  // the target in one tick instead of overshooting it.
  const double magnitude =
      std::min({rate, std::sqrt(limits_.max_angular_accel_rad_s2 * std::fabs(error_rad)),
                std::fabs(error_rad) / options_.control_period_s});
  const double target = error_rad >= 0.0 ? magnitude : -magnitude;
  hal::VelocityCommand command = brake(input);
  command.angular_rad_s = approach(input.measured_velocity.angular_rad_s, target,
                                   limits_.max_angular_accel_rad_s2 * dt_window_s_);
  return command;
}

bool MotionPlanner::reverse_is_clear(const Pose2& pose) const {
  // The depth camera looks forward; what is behind is known only from the map snapshot. Inside
  // the inflation already (the map drawn a few cm into the footprint by drift), backing off that
  // gets no closer to anything is allowed, as the dynamic window allows such arcs: otherwise a
  // robot pinned there cannot leave (aws_bookstore seed 3 failed every plan home, 8 in a row).
  const double needed_m = std::min(limits_.footprint_radius_m + options_.safety_margin_m,
                                   clearance_at(pose.position()) - 1e-3);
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
  const double linear_accel = limits_.max_linear_accel_m_s2;
  const double angular_accel = limits_.max_angular_accel_rad_s2;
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
  const double inflated_m = limits_.footprint_radius_m + options_.safety_margin_m;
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

hal::VelocityCommand MotionPlanner::guard(const MotionInput& input, hal::VelocityCommand command) {
  command.linear_m_s = clamp(command.linear_m_s, -limits_.max_linear_m_s, limits_.max_linear_m_s);
  command.angular_rad_s =
      clamp(command.angular_rad_s, -limits_.max_angular_rad_s, limits_.max_angular_rad_s);
  const double v = command.linear_m_s;
  if (!(v > 0.0) || field_.scan_points().empty()) return command;
  // Distance to stop from v: one tick of reaction plus braking at the linear acceleration limit.
  const double reaction_s = options_.control_period_s;
  const double accel = limits_.max_linear_accel_m_s2;
  const double stopping_m = v * reaction_s + v * v / (2.0 * accel);
  const double contact_m = limits_.footprint_radius_m + options_.stop_margin_m;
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
    for (const Point2& q : field_.scan_points()) {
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

}  // namespace sae::algos
