#pragma once
// The SAE mission's own parameters (paper sections III.B-E), with the paper's names and units;
// LH-ALC's decisions are LhAlcOptions (held here as `alc`), FE's part ExplorationOptions.
// Defaults and the reason for each are in fsm/README.md ("SAE parameters").
#include <cstddef>
#include <cstdint>
#include <string>

#include "fsm/planners/lh_alc_planner.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::fsm {

// SAE's own settings (sae.*). FE's part of SAE (section III.A: beta, zeta, the goal loop) and the
// way home are ExplorationOptions (explore.*), shared with the FE mission.
struct SaeOptions {
  double max_discovery_s = 3600.0;  // discovery ends (return home) after this
  double goal_yaw_tolerance_rad = 0.30;

  // LH-ALC's decisions (III.B-C): when a lighthouse is made, when one is revisited.
  LhAlcOptions alc;

  // Lighthouses (III.B).
  std::size_t max_lighthouses = 64;
  std::size_t max_keyframes_per_lighthouse = 64;
  int lighthouse_turns = 1;          // full in-place turns that make (or revisit) a lighthouse
  int home_extra_turns = 1;          // extra full turns at the home lighthouse (2 turns in all)
  double rotation_rate_rad_s = 0.5;  // in-place turn rate of every lighthouse rotation
  double rotation_yaw_tolerance_rad = 0.10;
  double lighthouse_position_tolerance_m = 0.30;  // arrival at a lighthouse
  double snapshot_wait_s = 2.0;  // wait this long for a snapshot taken after a rotation ended

  // GGS (III.D).
  double ggs_vertex_skip_distance_m = 1.0;  // hull vertices closer than this to a kept one skipped
  double ggs_snap_radius_m = 1.5;  // a vertex maps to a reachable cell at most this far away
  std::size_t ggs_max_vertices = 256;
  double ggs_position_tolerance_m = 0.30;

  // Failures and input.
  int max_step_attempts = 3;  // plans per step (travel leg, rotation) before skipping it
  int max_consecutive_motion_failures = 8;  // failed plans in a row (any planner) -> SafeStop
  int max_consecutive_invalid_inputs = 5;   // invalid ticks in a row -> SafeStop

  // Capacities and work.
  std::size_t max_keyframes = 8192;  // snapshot keyframe capacity (the hull input bound)
  std::size_t transition_log_capacity = 256;
  int max_steps_per_tick = 4;  // tick events dispatched per tick when a step ends without a plan

  Status validate() const;
  // The sae.* keys, with the paper's names (sae.view_score_threshold, sae.T0_s, sae.gamma,
  // sae.uncertainty_threshold_m2, ...).
  void declare_settings(SettingsScope scope);
  // Rotation of the home lighthouse: (lighthouse_turns + home_extra_turns) full turns.
  double home_rotation_rad() const;
  double lighthouse_rotation_rad() const;
};

}  // namespace sae::fsm
