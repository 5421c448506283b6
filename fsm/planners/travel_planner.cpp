#include "fsm/planners/travel_planner.hpp"

namespace sae::fsm {

void TravelPlanner::begin(Point2 target, double snap_radius_m) {
  stage_ = Stage::plan;
  started_ = false;
  target_ = target;
  requested_ = target;
  snap_radius_m_ = snap_radius_m;
}

void TravelPlanner::abandon(FrontierExplorer& explorer) {
  if (stage_ == Stage::plan || stage_ == Stage::snapped_plan) explorer.abandon_plan();
  stage_ = Stage::idle;
}

TravelPlanner::Progress TravelPlanner::end(Progress progress) {
  stage_ = Stage::idle;
  return progress;
}

TravelPlanner::Progress TravelPlanner::step(FrontierExplorer& explorer, ReachableCells& reachable,
                                            const algos::OccupancyGrid& grid, const Pose2& robot,
                                            const TravelSlice& slice, std::uint64_t& work_units) {
  switch (stage_) {
    case Stage::idle:
      return Progress::failed;
    case Stage::plan:
    case Stage::snapped_plan: {
      // A plan the explorer dropped meanwhile (an evaluation began) starts again.
      if (started_ && !explorer.planning()) started_ = false;
      algos::SearchStatus status = algos::SearchStatus::idle;
      const bool done = started_ ? explorer.continue_plan(slice.max_expansions, work_units, status)
                                 : explorer.begin_plan(grid, robot, target_, slice.max_expansions,
                                                       work_units, status);
      started_ = true;
      if (!done) return Progress::running;
      if (status == algos::SearchStatus::found) {
        if (stage_ == Stage::snapped_plan) ++snapped_plans_;
        return end(Progress::found);
      }
      if (stage_ == Stage::snapped_plan) return end(Progress::failed);
      // A target that is lethal or unreachable: the nearest reachable cell on the same costmap.
      const algos::Costmap& costmap = explorer.costmap();
      if (!costmap.built() ||
          reachable.begin_flood(costmap, costmap.cell_at(robot.position()), work_units) !=
              ReachableCells::FloodResult::flooded)
        return end(Progress::failed);
      stage_ = Stage::flood;
      return Progress::running;
    }
    case Stage::flood: {
      if (!reachable.step_flood(slice.max_cells, work_units)) return Progress::running;
      algos::CellIndex cell;
      if (!reachable.nearest(requested_, snap_radius_m_, cell, work_units))
        return end(Progress::failed);
      target_ = explorer.costmap().center_of(cell);
      stage_ = Stage::snapped_plan;
      started_ = false;
      return Progress::running;
    }
  }
  return Progress::failed;
}

}  // namespace sae::fsm
