#include "engine/tick_budget.hpp"

#include <string>

#include "hal/support/declared_ranges.hpp"
#include "hal/support/enum_name.hpp"

namespace sae::engine {

Status TickBudgetOptions::validate() const {
  // The visual front-end's budget is validated with the visual options.
  ValidationReport report("tick budget");
  check_declared_ranges(*this, report, "tick_budget");
  return report.status();
}

std::array<std::uint64_t, kTickStageCount> stage_budgets(const TickBudgetOptions& options,
                                                         std::size_t visual_work_units_per_tick) {
  std::array<std::uint64_t, kTickStageCount> budgets{};
  budgets[static_cast<std::size_t>(TickStage::perception)] = options.perception_work_units;
  budgets[static_cast<std::size_t>(TickStage::visual)] = visual_work_units_per_tick;
  budgets[static_cast<std::size_t>(TickStage::slam)] = options.slam_work_units;
  budgets[static_cast<std::size_t>(TickStage::relocaliser)] = options.relocaliser_work_units;
  budgets[static_cast<std::size_t>(TickStage::snapshot)] = options.snapshot_work_units;
  budgets[static_cast<std::size_t>(TickStage::mission)] = options.mission_work_units;
  budgets[static_cast<std::size_t>(TickStage::motion)] = options.motion_work_units;
  budgets[static_cast<std::size_t>(TickStage::calibration)] = options.calibration_work_units;
  return budgets;
}

const char* budget_key(TickStage stage) {
  return enum_name(stage, {"tick_budget.perception_work_units", "visual.work_units_per_tick",
                           "tick_budget.slam_work_units", "tick_budget.relocaliser_work_units",
                           "tick_budget.snapshot_work_units", "tick_budget.mission_work_units",
                           "tick_budget.motion_work_units", "tick_budget.calibration_work_units"});
}

void TickBudgetOptions::declare_settings(SettingsScope scope) {
  const Range budget{1, 1e12};
  scope.count("perception_work_units", perception_work_units, "work units", budget);
  scope.count("slam_work_units", slam_work_units, "work units", budget);
  scope.count("relocaliser_work_units", relocaliser_work_units, "work units", budget);
  scope.count("snapshot_work_units", snapshot_work_units, "work units", budget);
  scope.count("mission_work_units", mission_work_units, "work units", budget);
  scope.count("motion_work_units", motion_work_units, "work units", budget);
  scope.count("calibration_work_units", calibration_work_units, "work units", budget);
}

}  // namespace sae::engine
