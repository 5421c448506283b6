#pragma once
// The frontier-exploration goal loop, the one both missions run (FE alone, SAE inside its
// Discovery phase): frontiers are re-evaluated at a fixed rate (the paper: "we re-evaluate all
// frontiers at a fixed rate"), each evaluation a sliced search that advances a bounded number of
// cells per tick; a goal is kept while it stays the cheapest (the zeta term), seen through once
// the robot is within commit distance, blacklisted only on a real failure (field notes item 1),
// and given up when it is chosen again right after it was reached (its frontier cannot be seen
// from there). The mission sends the plans and decides what "exploration complete" leads to.
#include <cstdint>

#include "algos/motion/motion_planner.hpp"
#include "algos/planning/frontier_cost.hpp"
#include "fsm/planners/frontier_explorer.hpp"
#include "hal/support/status.hpp"

namespace sae::fsm {

struct GoalLoopOptions {
  double reevaluation_period_s = 1.0;  // frontiers re-evaluated at this period
  // Work limit of the goal search per tick (cells expanded); an evaluation spans ticks.
  std::size_t search_expansions_per_tick = 15000;
  // Consecutive evaluations that find frontiers but no usable goal before the loop says so.
  int unreachable_evaluations_to_end = 3;

  Status validate() const;
};

struct GoalLoopStatistics {
  std::uint64_t evaluations = 0;
  std::uint64_t goals = 0;          // plans sent toward a frontier viewpoint
  std::uint64_t goal_switches = 0;  // a new goal replaced an active one
  std::uint64_t goals_reached = 0;
  std::uint64_t goals_failed = 0;
  std::uint64_t blacklisted = 0;
};

enum class GoalLoopAction : std::uint8_t {
  none,                   // nothing new this tick (an evaluation may be under way)
  goal_kept,              // an evaluation chose the active goal again, or gave up a reached one
  send_goal,              // a new goal: send explorer.path(), then goal_sent() or goal_refused()
  exploration_complete,   // no reachable frontier remains
  frontiers_unreachable,  // unreachable_evaluations_to_end evaluations without a usable goal
};

class FrontierGoalLoop {
 public:
  Status configure(const GoalLoopOptions& options);
  // The loop (re)starts: any goal plan is gone, an evaluation begins on the next tick.
  void enter(FrontierExplorer& explorer, double now_s);
  // The goal plan ended with `outcome`. True for a real failure (the goal is then blacklisted on
  // `grid`); preempted and cancelled plans are not failures.
  bool plan_ended(algos::MotionOutcome outcome, FrontierExplorer& explorer,
                  const algos::OccupancyGrid& grid, double now_s);
  // One tick. `may_plan`: a snapshot exists and the mission has not sent a plan this tick.
  GoalLoopAction tick(FrontierExplorer& explorer, const algos::OccupancyGrid& grid,
                      const Pose2& robot, double now_s, bool may_plan, std::uint64_t& work_units);
  // After send_goal: the plan went out, or the mission refused it (blacklisted).
  void goal_sent(const FrontierExplorer& explorer);
  void goal_refused(FrontierExplorer& explorer, const algos::OccupancyGrid& grid, double now_s);
  // The mission acted on frontiers_unreachable (a look-around): count afresh.
  void reset_unreachable() { unreachable_count_ = 0; }

  bool has_goal() const { return has_goal_; }
  const algos::PreviousGoal& previous() const { return previous_; }
  const GoalLoopStatistics& statistics() const { return statistics_; }

 private:
  void blacklist(FrontierExplorer& explorer, const algos::OccupancyGrid& grid, double now_s);

  GoalLoopOptions options_;
  bool has_goal_ = false;
  bool reached_goal_ = false;
  Point2 reached_position_;
  algos::PreviousGoal previous_;
  double next_evaluation_s_ = 0.0;
  bool evaluation_requested_ = false;  // a plan ended: evaluate without waiting for the period
  int unreachable_count_ = 0;
  GoalLoopStatistics statistics_;
};

}  // namespace sae::fsm
