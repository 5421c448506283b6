#include "fsm/missions/mission.hpp"

#include <cmath>

namespace sae::fsm {

bool motion_plan_ended(const algos::MotionStatus& status, std::uint32_t plan_id,
                       algos::MotionOutcome& outcome) {
  if (status.plan_id == plan_id) {
    outcome = status.outcome;
    return outcome != algos::MotionOutcome::active && outcome != algos::MotionOutcome::idle;
  }
  if (status.previous.plan_id == plan_id) {
    outcome = status.previous.outcome;
    return true;
  }
  return false;
}

bool clear_path_start(const algos::OccupancyGrid& grid, algos::Plan& plan) {
  std::size_t first = 0;
  while (first < plan.path.size() &&
         grid.state_or_unknown(grid.cell_at(plan.path[first])) == algos::CellState::occupied)
    ++first;
  if (first == plan.path.size()) return false;
  for (std::size_t i = first; i < plan.path.size(); ++i)
    if (grid.state_or_unknown(grid.cell_at(plan.path[i])) == algos::CellState::occupied)
      return false;
  if (first > 0) {
    for (std::size_t i = first; i < plan.path.size(); ++i) plan.path[i - first] = plan.path[i];
    plan.path.resize(plan.path.size() - first);
  }
  return true;
}

const char* mission_input_problem(const MissionInput& input, bool started, hal::TimeNs last_now_ns,
                                  int grid_width, int grid_height, double grid_resolution_m,
                                  Point2 grid_origin) {
  if (input.motion == nullptr) return "invalid input: no motion status";
  if (input.snapshot == nullptr) return "invalid input: no world snapshot";
  if (!std::isfinite(input.pose.x) || !std::isfinite(input.pose.y) ||
      !std::isfinite(input.pose.yaw))
    return "invalid input: non-finite robot pose";
  if (started && input.now_ns < last_now_ns) return "invalid input: time went backwards";
  const algos::OccupancyGrid& g = input.snapshot->grid;
  if (g.width() != grid_width || g.height() != grid_height ||
      g.resolution_m() != grid_resolution_m || g.origin().x != grid_origin.x ||
      g.origin().y != grid_origin.y)
    return "invalid input: snapshot grid geometry differs from the one given to reserve()";
  return nullptr;
}

}  // namespace sae::fsm
