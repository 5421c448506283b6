#pragma once
// What the two explorations share (FE's section III.A, the goal loop, the way home), read by FE
// and SAE alike from the `explore.*` keys, so that a beta tuned for one is the beta of both.
#include "fsm/planners/frontier_explorer.hpp"
#include "fsm/planners/frontier_goal_loop.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::fsm {

struct ExplorationOptions {
  // beta is explorer.cost.beta_m_per_rad, zeta is explorer.cost.zeta_m.
  FrontierExplorerOptions explorer;
  GoalLoopOptions goal_loop;  // re-evaluation period, search slice, when to give up
  double goal_position_tolerance_m = 0.25;
  double home_position_tolerance_m = 0.20;  // inside the 0.3 m the success rule allows
  double home_yaw_tolerance_rad = 0.20;     // inside 15 degrees
  int max_home_attempts = 8;  // path plans toward home (each on a fresh snapshot) before failing

  Status validate() const;
  // explore.beta, explore.zeta, explore.reevaluation_period_s, explore.goal_position_tolerance_m,
  // explore.home_position_tolerance_m, explore.home_yaw_tolerance_rad, explore.max_home_attempts.
  void declare_settings(SettingsScope scope);
};

}  // namespace sae::fsm
