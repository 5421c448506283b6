#include "fsm/missions/exploration_options.hpp"

#include "hal/support/declared_ranges.hpp"
#include "hal/support/pose2.hpp"

namespace sae::fsm {

Status ExplorationOptions::validate() const {
  Status s = explorer.validate();
  if (!s) return s.with_context("exploration");
  s = goal_loop.validate();
  if (!s) return s.with_context("exploration");
  ValidationReport report("exploration");
  check_declared_ranges(*this, report, "");
  return report.status();
}

void ExplorationOptions::declare_settings(SettingsScope scope) {
  // The paper's names for the frontier cost's weights; these three are checked by the explorer's
  // and the goal loop's own validate().
  scope.real("beta", explorer.cost.beta_m_per_rad, "m/rad");
  scope.real("zeta", explorer.cost.zeta_m, "m");
  scope.real("reevaluation_period_s", goal_loop.reevaluation_period_s, "s");
  scope.real("goal_position_tolerance_m", goal_position_tolerance_m, "m", {0.01, 2.0});
  scope.real("home_position_tolerance_m", home_position_tolerance_m, "m", {0.01, 2.0});
  scope.real("home_yaw_tolerance_rad", home_yaw_tolerance_rad, "rad", {0.01, kPi});
  scope.integer("max_home_attempts", max_home_attempts, "plans", {1, 100});
}

}  // namespace sae::fsm
