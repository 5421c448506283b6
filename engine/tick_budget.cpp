#include "engine/tick_budget.hpp"

#include <string>

namespace sae::engine {

Status TickBudgetOptions::validate() const {
  ValidationReport report("tick budget");
  const auto budgets = stage_budgets(*this, 1);
  for (std::size_t i = 0; i < kTickStageCount; ++i) {
    const auto stage = static_cast<TickStage>(i);
    if (stage == TickStage::visual) continue;  // validated with the visual options
    report.require(budgets[i] >= 1 && budgets[i] <= 1000000000000ull,
                   std::string(budget_key(stage)) + " = " + std::to_string(budgets[i]) +
                       " work units is outside [1, 1e12]");
  }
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
  switch (stage) {
    case TickStage::perception:
      return "tick_budget.perception_work_units";
    case TickStage::visual:
      return "visual.work_units_per_tick";
    case TickStage::slam:
      return "tick_budget.slam_work_units";
    case TickStage::relocaliser:
      return "tick_budget.relocaliser_work_units";
    case TickStage::snapshot:
      return "tick_budget.snapshot_work_units";
    case TickStage::mission:
      return "tick_budget.mission_work_units";
    case TickStage::motion:
      return "tick_budget.motion_work_units";
    case TickStage::calibration:
      return "tick_budget.calibration_work_units";
  }
  return "?";
}

void TickBudgetOptions::declare_settings(SettingsScope scope) {
  scope.count("perception_work_units", perception_work_units, "work units");
  scope.count("slam_work_units", slam_work_units, "work units");
  scope.count("relocaliser_work_units", relocaliser_work_units, "work units");
  scope.count("snapshot_work_units", snapshot_work_units, "work units");
  scope.count("mission_work_units", mission_work_units, "work units");
  scope.count("motion_work_units", motion_work_units, "work units");
  scope.count("calibration_work_units", calibration_work_units, "work units");
}

}  // namespace sae::engine
