#include "fsm/missions/sae_options.hpp"

#include <cmath>

#include "hal/support/declared_ranges.hpp"

namespace sae::fsm {

Status SaeOptions::validate() const {
  const Status a = alc.validate();
  if (!a) return a.with_context("sae mission");
  ValidationReport r("sae mission");
  check_declared_ranges(*this, r, "");  // the LH-ALC's keys as well, valid by now
  // The fields no key sets.
  const auto whole = ValidationReport::Numbers::whole;
  r.require_range("goal_yaw_tolerance_rad", goal_yaw_tolerance_rad, 0.01, kPi, "rad");
  r.require_range("max_lighthouses", max_lighthouses, 1, 4096, "", whole);
  r.require_range("max_keyframes_per_lighthouse", max_keyframes_per_lighthouse, 1, 4096, "", whole);
  r.require_range("rotation_yaw_tolerance_rad", rotation_yaw_tolerance_rad, 0.01, 1.0, "rad");
  r.require_range("lighthouse_position_tolerance_m", lighthouse_position_tolerance_m, 0.01, 2.0,
                  "m");
  r.require_range("snapshot_wait_s", snapshot_wait_s, 0.0, 60.0, "s");
  r.require_range("ggs_max_vertices", ggs_max_vertices, 1, 65536, "", whole);
  r.require_range("ggs_position_tolerance_m", ggs_position_tolerance_m, 0.01, 2.0, "m");
  r.require_range("max_step_attempts", max_step_attempts, 1, 100, "", whole);
  r.require_range("max_consecutive_motion_failures", max_consecutive_motion_failures, 1, 1000, "",
                  whole);
  r.require_range("max_consecutive_invalid_inputs", max_consecutive_invalid_inputs, 1, 1000,
                  "ticks", whole);
  r.require_range("max_keyframes", max_keyframes, 1, 16777216, "", whole);
  r.require_range("transition_log_capacity", transition_log_capacity, 1, 1000000, "entries", whole);
  r.require_range("max_steps_per_tick", max_steps_per_tick, 1, 16, "", whole);
  return r.status();
}

double SaeOptions::home_rotation_rad() const {
  return 2.0 * kPi * static_cast<double>(lighthouse_turns + home_extra_turns);
}
double SaeOptions::lighthouse_rotation_rad() const {
  return 2.0 * kPi * static_cast<double>(lighthouse_turns);
}

void SaeOptions::declare_settings(SettingsScope scope) {
  // Moved to explore.* (issue 19): FE reads them as well.
  scope.renamed("beta", "explore.beta");
  scope.renamed("zeta", "explore.zeta");
  scope.renamed("reevaluation_period_s", "explore.reevaluation_period_s");
  scope.renamed("home_position_tolerance_m", "explore.home_position_tolerance_m");
  scope.real("max_discovery_s", max_discovery_s, "s", {1.0, 1e6});
  alc.declare_settings(scope);
  scope.integer("lighthouse_turns", lighthouse_turns, "turns", {1, 4});
  scope.integer("home_extra_turns", home_extra_turns, "turns", {0, 4});
  scope.real("rotation_rate_rad_s", rotation_rate_rad_s, "rad/s", {0.05, 3.0});
  scope.real("ggs_vertex_skip_distance_m", ggs_vertex_skip_distance_m, "m", {0.0, 100.0});
  scope.real("ggs_snap_radius_m", ggs_snap_radius_m, "m", {0.0, 20.0});
}

}  // namespace sae::fsm
