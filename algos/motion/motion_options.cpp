// MotionOptions::validate(): every option's range and the checks between options.
#include <cmath>

#include "algos/motion/motion_math.hpp"
#include "algos/motion/motion_planner.hpp"
#include "hal/support/declared_ranges.hpp"

namespace sae::algos {

using motion_detail::finite;

Status MotionOptions::validate() const {
  ValidationReport r("motion planner");
  constexpr auto whole = ValidationReport::Numbers::whole;  // counts
  check_declared_ranges(*this, r, "");
  r.require_range("path_capacity", path_capacity, 1, 1u << 20, "waypoints", whole);
  r.require_range("max_scan_beams", max_scan_beams, 1, 8192, "beams", whole);
  r.require_range("control_period_s", control_period_s, 0.005, 1.0, "s");
  r.require_range("max_linear_m_s", max_linear_m_s, 0.01, 5.0, "m/s");
  r.require_range("max_angular_rad_s", max_angular_rad_s, 0.05, 10.0, "rad/s");
  r.require_range("rotation_rate_rad_s", rotation_rate_rad_s, 0.01, 5.0, "rad/s");
  r.require_range("horizon_s", horizon_s, 0.2, 5.0, "s");
  r.require_range("window_s", window_s, 0.01, 5.0, "s");
  r.require_range("sim_step_s", sim_step_s, 0.01, 0.5, "s");
  r.require(!(horizon_s / sim_step_s > 200.0), "horizon_s / sim_step_s must be at most 200 steps");
  r.require(sim_step_s <= horizon_s, "sim_step_s must not exceed horizon_s");
  r.require_range("linear_samples", linear_samples, 2, 51, "", whole);
  r.require_range("angular_samples", angular_samples, 3, 101, "", whole);
  r.require_range("footprint_radius_m", footprint_radius_m, 0.01, 2.0, "m");
  r.require_range("stop_margin_m", stop_margin_m, 0.0, 0.5, "m");
  r.require_range("clearance_cap_m", clearance_cap_m, 0.01, 2.0, "m");
  r.require(finite(unobserved_margin_m) && unobserved_margin_m <= 0.5,
            "unobserved_margin_m must be a finite number of metres at most 0.5 (negative: off)");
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
  r.require_range("blocked_ticks_before_recovery", blocked_ticks_before_recovery, 1, 10000, "ticks",
                  whole);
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

void MotionOptions::declare_settings(SettingsScope scope) {
  scope.real("safety_margin_m", safety_margin_m, "m", {0.0, 1.0});
  scope.real("unobserved_margin_m", unobserved_margin_m, "m");  // finite, at most 0.5; < 0: off
  scope.real("lookahead_m", lookahead_m, "m", {0.05, 5.0});
}

}  // namespace sae::algos
