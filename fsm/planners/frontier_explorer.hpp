#pragma once
// The frontier-exploration planner (FE): from one world snapshot, wavefront frontiers, one
// viewpoint per frontier, the paper's cost C(V;R,G) = L + beta*A + zeta*[V != G] with L from one
// Dijkstra field over the inflated costmap, greedy choice, and the path to the chosen viewpoint.
// Also plans the path home. Pure composition of the algos/planning modules; all storage reserved
// in reserve().
#include <cstddef>
#include <cstdint>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/astar.hpp"
#include "algos/planning/blacklist.hpp"
#include "algos/planning/costmap.hpp"
#include "algos/planning/frontier_cost.hpp"
#include "algos/planning/frontier_detector.hpp"
#include "algos/planning/viewpoint.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/status.hpp"

namespace sae::fsm {

struct FrontierExplorerOptions {
  algos::CostmapOptions costmap;
  algos::FrontierOptions frontiers;
  algos::ViewpointOptions viewpoints;
  algos::FrontierCostOptions cost;
  algos::BlacklistOptions blacklist;
  algos::AstarOptions search;
  double blacklist_radius_m = 0.5;  // a failed viewpoint blocks candidates this close
  double path_spacing_m = 0.15;     // waypoint spacing of plans sent to the motion planner
  std::size_t max_path_points = 4096;
  // A goal whose viewpoint is this close (straight line) is kept until it is reached or fails:
  // re-evaluation does not preempt it. Near a cluster of small frontiers (chair legs) two
  // viewpoints beside the robot can otherwise take turns as the view changes, and the robot
  // turns back and forth for ever (a 2-cycle seen on aws_small_house: 585 goal switches, stuck
  // from 690 s). 0: never commit.
  double commit_distance_m = 1.0;
  // A robot inside the lethal band with no step out of it (the map closed in around it: a tight
  // spot, or walls a loop correction moved) would get no path at all; searches then start from
  // the nearest non-lethal cell within this radius reachable through cells the bare footprint
  // fits in (obstacle distance >= footprint radius), and plans begin with that way out. 0: off.
  double escape_radius_m = 1.0;
  // A plan_to() that finds no path is tried again on the costmap inflated by this margin only
  // (0: the bare footprint). Negative: off. Frontier selection never relaxes (an unreachable
  // frontier is left, not squeezed towards).
  double relaxed_margin_m = 0.0;
  // A sliced evaluation updates the costmap this many cells per call (a map rebuild changes the
  // whole 640 k-cell grid: about 8 slices of ~1 ms here instead of one of ~8 ms).
  std::size_t costmap_cells_per_step = 80000;
  // A full frontier detection (after a map rebuild, or when the robot's free region may have
  // split) spreads its search over calls of about this many cells; it would take 3-4 ms here in
  // one. The viewpoints then come in the call after the detection's last slice.
  std::size_t frontier_cells_per_step = 20000;

  Status validate() const;
};

enum class ExplorerOutcome : std::uint8_t {
  selected,     // goal and path ready
  no_frontier,  // exploration complete: no reachable frontier remains
  unreachable,  // frontiers remain but none can be used (reason in selection())
  not_ready,    // no snapshot yet, or the robot is outside the map
};
const char* to_string(ExplorerOutcome outcome);

class FrontierExplorer {
 public:
  // True when the active goal `goal` is within commit_distance_m of the robot: the mission then
  // skips re-evaluation and lets the plan finish.
  bool committed(const Pose2& robot, const algos::PreviousGoal& goal) const {
    return goal.valid && distance(robot.position(), goal.viewpoint) <= options_.commit_distance_m;
  }
  static std::size_t bytes_required(const FrontierExplorerOptions& options,
                                    const algos::OccupancyGrid& geometry);
  // Start-up, for grids of the geometry of `geometry` (the snapshot grid).
  Status reserve(const FrontierExplorerOptions& options, const algos::OccupancyGrid& geometry);

  // One evaluation on `grid` (a snapshot) from the robot pose. Work units are added.
  // Without a changed box: everything is rebuilt (simple, O(grid)).
  ExplorerOutcome evaluate(const algos::OccupancyGrid& grid, const Pose2& robot,
                           const algos::PreviousGoal& previous, double now_s,
                           std::uint64_t& work_units);
  algos::SearchStatus plan_to(const algos::OccupancyGrid& grid, const Pose2& robot, Point2 target,
                              std::uint64_t& work_units);
  // `changed` holds every cell changed since the previous evaluate()/plan_to() (the costmap and
  // the frontiers are updated only there); an empty box with a first call builds everything.
  ExplorerOutcome evaluate(const algos::OccupancyGrid& grid, const algos::CellBox& changed,
                           const Pose2& robot, const algos::PreviousGoal& previous, double now_s,
                           std::uint64_t& work_units);
  // The same evaluation sliced over ticks: begin_evaluation() does the incremental map work
  // (costmap, frontiers, viewpoints: a few thousand cells after a scan) and starts the cost
  // search; continue_evaluation() advances the search by at most `max_expansions` per call and
  // returns running until the outcome is known.
  // Both return true once `outcome` holds the result (false: call continue_evaluation() again).
  bool begin_evaluation(const algos::OccupancyGrid& grid, const algos::CellBox& changed,
                        const Pose2& robot, const algos::PreviousGoal& previous, double now_s,
                        std::uint64_t& work_units, ExplorerOutcome& outcome);
  bool continue_evaluation(std::size_t max_expansions, std::uint64_t& work_units,
                           ExplorerOutcome& outcome);
  // Missions hand the explorer every snapshot's changed box; begin_evaluation() and begin_plan()
  // then update the costmap and frontiers only where the map changed since their last update (a
  // snapshot after a map rebuild marks the whole grid).
  void note_changes(const algos::CellBox& changed) { noted_changes_.include(changed); }
  bool begin_evaluation(const algos::OccupancyGrid& grid, const Pose2& robot,
                        const algos::PreviousGoal& previous, double now_s,
                        std::uint64_t& work_units, ExplorerOutcome& outcome);
  bool evaluating() const { return evaluating_; }
  // The evaluation has reached its cost search (its next call is a search slice).
  bool searching() const { return evaluating_ && searching_; }
  // Drops a sliced evaluation in progress (its inputs went stale); map work already done stays,
  // and a costmap update under way is finished first (the costmap must stay consistent).
  void abandon_evaluation();

  // The goal chosen by the last evaluate() (when it returned selected).
  const algos::Viewpoint& goal() const { return goal_; }
  const algos::Frontier& goal_frontier() const { return goal_frontier_; }
  const algos::Selection& selection() const { return selection_; }
  // Map-frame waypoints from the robot to the goal, resampled at path_spacing_m.
  const FixedVector<Point2>& path() const { return path_; }
  // A plan or an evaluation that spans ticks starts from where the robot was when it began; the
  // robot may have driven a metre since (seen on aws_small_house: a path sent 1.3 m behind the
  // robot turned it back into chair legs). This drops the waypoints the robot has already passed:
  // those before the one nearest `robot` among the first stretch of the path no longer than the
  // robot can have driven along it (its straight distance from the path's start, plus a margin).
  void start_path_at(Point2 robot);
  double path_length_m() const { return path_length_m_; }

  // Path from the robot to `target` on the costmap of the last evaluate() (A*, full search).
  algos::SearchStatus plan_to(const algos::OccupancyGrid& grid, const algos::CellBox& changed,
                              const Pose2& robot, Point2 target, std::uint64_t& work_units);

  // plan_to() sliced over ticks, as missions use it: begin_plan() preempts an evaluation, takes
  // every noted change and starts the costmap update; each continue_plan() then does one slice:
  // costmap_cells_per_step cells of the update, or max_expansions cells of the search, or of the
  // relaxed retry's rebuild and search, or of the rebuild that restores the margin. Both return
  // true once `status` holds the result (found: path() is the path). The grid must outlive the
  // plan (the snapshot's does); changes made to it meanwhile are noted for the next update.
  bool begin_plan(const algos::OccupancyGrid& grid, const Pose2& robot, Point2 target,
                  std::size_t max_expansions, std::uint64_t& work_units,
                  algos::SearchStatus& status);
  bool continue_plan(std::size_t max_expansions, std::uint64_t& work_units,
                     algos::SearchStatus& status);
  bool planning() const { return plan_stage_ != PlanStage::idle; }
  // Drops a plan in progress; the costmap is left consistent (a margin relaxed for the retry is
  // restored and the next update rebuilds every cell; an update's box goes back to the noted
  // changes).
  void abandon_plan();

  // Records a real failure at the goal (never for preempted or cancelled plans).
  algos::BlacklistAddResult blacklist_goal(const algos::OccupancyGrid& grid, Point2 where,
                                           double now_s);
  const algos::Blacklist& blacklist() const { return blacklist_; }
  const algos::FrontierDetector& detector() const { return detector_; }
  const algos::ViewpointGenerator& viewpoints() const { return viewpoint_generator_; }
  const algos::Costmap& costmap() const { return costmap_; }
  const algos::GridPlanner& planner() const { return planner_; }
  const FrontierExplorerOptions& options() const { return options_; }

 private:
  void resample_path();
  ExplorerOutcome begin(const algos::OccupancyGrid& grid, const algos::CellBox& given,
                        const Pose2& robot, const algos::PreviousGoal& previous, double now_s,
                        std::uint64_t& work_units);
  ExplorerOutcome finish();
  // The evaluation's stages after the costmap update: frontiers, viewpoints, the search's start.
  ExplorerOutcome after_costmap(std::uint64_t& work_units);
  // One slice of a full frontier detection; true when the evaluation's call is over.
  bool step_frontiers(std::uint64_t& work_units, ExplorerOutcome& outcome);
  // The viewpoints and the start of the cost search, once the frontiers are known.
  ExplorerOutcome after_frontiers(algos::FrontierStatus detected, std::uint64_t& work_units);

  FrontierExplorerOptions options_;
  std::uint64_t escapes_ = 0;
  std::uint64_t relaxed_plans_ = 0;

 public:
  // Searches that had to start from a way out of the lethal band.
  std::uint64_t escapes() const { return escapes_; }
  // plan_to() calls that found a path only with the relaxed margin.
  std::uint64_t relaxed_plans() const { return relaxed_plans_; }

 private:
  algos::Costmap costmap_;
  algos::FrontierDetector detector_;
  algos::ViewpointGenerator viewpoint_generator_;
  algos::GridPlanner planner_;
  algos::FrontierSelector selector_;
  algos::Blacklist blacklist_;
  // Where searches start (the robot's cell, or the end of the way out of the lethal band) and
  // the way out itself (robot cell first, start cell excluded), found by a breadth-first search
  // over a square window around the robot.
  algos::CellIndex search_start(algos::CellIndex robot_cell);
  bool prepend_escape();
  enum class PlanStage : std::uint8_t {
    idle,
    update,          // the costmap update that takes the noted changes
    search,          // A* on the updated costmap
    relaxed_update,  // the costmap rebuilt with relaxed_margin_m
    relaxed_search,  // A* on it
    restore_update,  // the costmap rebuilt with the configured margin (the result is known)
  };
  // Starts the search of the plan stage that follows a costmap update; true once the status is
  // known without a search step (an endpoint refused).
  bool start_plan_search(std::uint64_t& work_units, algos::SearchStatus& status);
  // The path of a finished search (found), or the status it ended with.
  algos::SearchStatus finish_plan_search(algos::SearchStatus status);
  // A search of the plan ended with `status`: after the first one the relaxed retry starts (false)
  // or the plan ends (true, `out` set); after the relaxed one the margin is restored.
  bool search_ended(algos::SearchStatus status, algos::SearchStatus& out);
  bool start_rebuild(PlanStage stage);
  FixedVector<algos::CellIndex> escape_cells_;
  FixedVector<std::int8_t> escape_parent_;  // per window cell: direction to its parent, -1 unseen
  FixedVector<std::uint32_t> escape_queue_;
  FixedVector<algos::CellIndex> cells_;
  FixedVector<Point2> path_;
  algos::Viewpoint goal_;
  algos::Frontier goal_frontier_;
  algos::Selection selection_;
  double path_length_m_ = 0.0;
  bool detected_once_ = false;
  bool evaluating_ = false;
  bool searching_ = false;  // the evaluation's cost search runs (its costmap update is done)
  // The costmap is done and a full frontier detection runs in slices (it outlives an abandoned
  // evaluation: the next one carries it on).
  bool detecting_ = false;
  bool viewpoints_pending_ = false;  // the detection is done; the viewpoints come next
  algos::FrontierStatus detection_status_ = algos::FrontierStatus::ok;
  const algos::OccupancyGrid* grid_ = nullptr;
  algos::CellBox evaluation_changes_;  // the box of the evaluation's costmap update
  double evaluation_now_s_ = 0.0;
  Pose2 robot_;
  algos::PreviousGoal previous_;
  std::size_t expansions_before_ = 0;
  algos::CellBox frontier_changes_;  // changes the frontier detector has not seen yet
  algos::CellBox noted_changes_;     // changes the costmap has not seen yet (note_changes())
  // The plan in progress.
  PlanStage plan_stage_ = PlanStage::idle;
  const algos::OccupancyGrid* plan_grid_ = nullptr;
  Pose2 plan_robot_;
  Point2 plan_target_;
  algos::CellBox plan_changes_;  // the box of the plan's costmap update
  algos::SearchStatus plan_result_ = algos::SearchStatus::idle;  // known while restoring
  std::size_t plan_expansions_before_ = 0;
};

}  // namespace sae::fsm
