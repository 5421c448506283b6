#pragma once
// A travel plan to a fixed target, as the SAE mission plans its steps (lighthouses, GGS legs,
// home), sliced over ticks: the explorer's A* to the target; when that finds no path, the target
// snaps to the nearest reachable costmap cell within the snap radius (a sliced flood of the
// cells reachable from the robot) and is planned again. Each step() does one slice: a slice of
// the explorer's plan (its costmap update or search) or of the flood, so no tick runs a whole
// grid-wide pass.
#include <cstddef>
#include <cstdint>

#include "algos/mapping/occupancy_grid.hpp"
#include "fsm/planners/frontier_explorer.hpp"
#include "fsm/planners/ggs_planner.hpp"

namespace sae::fsm {

struct TravelSlice {
  std::size_t max_expansions = 15000;  // A* cells expanded per slice
  std::size_t max_cells = 80000;       // flood cells visited per slice
};

class TravelPlanner {
 public:
  enum class Progress : std::uint8_t { running, found, failed };

  // A new plan (one in progress is dropped). Nothing is computed until step().
  void begin(Point2 target, double snap_radius_m);
  // One slice. `grid` is the snapshot's (it outlives the plan), `robot` the current pose (a
  // stage that starts takes it). found: explorer.path() is the path.
  Progress step(FrontierExplorer& explorer, ReachableCells& reachable,
                const algos::OccupancyGrid& grid, const Pose2& robot, const TravelSlice& slice,
                std::uint64_t& work_units);
  bool active() const { return stage_ != Stage::idle; }
  // Drops the plan; the explorer's costmap is left consistent.
  void abandon(FrontierExplorer& explorer);
  // Plans that needed the snap to the nearest reachable cell.
  std::uint64_t snapped_plans() const { return snapped_plans_; }

 private:
  enum class Stage : std::uint8_t { idle, plan, flood, snapped_plan };
  Progress end(Progress progress);

  Stage stage_ = Stage::idle;
  bool started_ = false;  // the current plan stage's begin_plan() was called
  Point2 target_;         // the snapped target in the snapped_plan stage
  Point2 requested_;
  double snap_radius_m_ = 0.0;
  std::uint64_t snapped_plans_ = 0;
};

}  // namespace sae::fsm
