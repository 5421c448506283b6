#pragma once
// Each stage of the tick has a budget of work units per tick (counted, never timed: a work unit is
// the stage's own unit of bounded work, a grid cell updated, a rollout step, a descriptor
// compared). Where a stage's work per tick is bounded by its slice settings and capacities, the
// engine computes that bound at start-up and refuses a budget below it, naming both; the mission's
// planners are sliced by their own settings (fsm/README.md) and checked against theirs as they
// run. Every tick that passes a stage's budget is counted (tick_stage_budget_overruns in
// summary.json), so a whole-mission test can assert that none does.
#include <array>
#include <cstddef>
#include <cstdint>

#include "engine/tick_statistics.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::engine {

// Work units per tick for each stage. The visual front-end's is visual.work_units_per_tick (its
// pipeline slices itself against it). Defaults: the default configuration's bounds with headroom,
// and for the mission (no bound by construction) about 3x its largest tick in the whole-mission
// tests (122 k work units: FE on the default world).
struct TickBudgetOptions {
  // Depth pixels of one frame plus one scan's cells (20 k at the default sensor and 5 cm map).
  std::size_t perception_work_units = 50000;
  // One factorisation of the full graph, or slam.rebuild_keyframes_per_tick scans rebuilt.
  std::size_t slam_work_units = 1000000;
  // One window of relocalisation.saved_keyframes_per_tick saved keyframes.
  std::size_t relocaliser_work_units = 20000;
  // The snapshot's output hash over the changed cells: the whole grid after a map rebuild.
  std::size_t snapshot_work_units = 1000000;
  // The state machine and its planners (costmap, frontier, search and viewpoint slices).
  std::size_t mission_work_units = 400000;
  // The local clearance field's window and the dynamic window's rollouts.
  std::size_t motion_work_units = 50000;
  // ICP iterations of the odometry calibration's scan matching.
  std::size_t calibration_work_units = 20000;

  Status validate() const;
  // Its keys, under the scope its owner gives (hal/support/settings_registry.hpp).
  void declare_settings(SettingsScope scope);
};

// The budget of each stage, in TickStage order (visual's from its own setting).
std::array<std::uint64_t, kTickStageCount> stage_budgets(const TickBudgetOptions& options,
                                                         std::size_t visual_work_units_per_tick);
// The setting that holds a stage's budget, as typed in a configuration file.
const char* budget_key(TickStage stage);

}  // namespace sae::engine
