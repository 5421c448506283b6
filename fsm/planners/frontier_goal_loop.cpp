#include "fsm/planners/frontier_goal_loop.hpp"

namespace sae::fsm {

Status GoalLoopOptions::validate() const {
  ValidationReport report("goal loop");
  report.require_range("reevaluation_period_s", reevaluation_period_s, 0.05, 60.0, "s");
  const auto whole = ValidationReport::Numbers::whole;
  report.require_range("search_expansions_per_tick", search_expansions_per_tick, 1, 1e8, "cells",
                       whole);
  report.require_range("unreachable_evaluations_to_end", unreachable_evaluations_to_end, 1, 1000,
                       "", whole);
  return report.status();
}

Status FrontierGoalLoop::configure(const GoalLoopOptions& options) {
  if (Status s = options.validate(); !s) return s;
  options_ = options;
  *this = FrontierGoalLoop{};
  options_ = options;
  return Status::ok();
}

void FrontierGoalLoop::enter(FrontierExplorer& explorer, double now_s) {
  has_goal_ = false;
  previous_.valid = false;
  next_evaluation_s_ = now_s;
  explorer.abandon_evaluation();
}

void FrontierGoalLoop::blacklist(FrontierExplorer& explorer, const algos::OccupancyGrid& grid,
                                 double now_s) {
  if (explorer.blacklist_goal(grid, explorer.goal().pose.position(), now_s) ==
      algos::BlacklistAddResult::added)
    ++statistics_.blacklisted;
}

bool FrontierGoalLoop::plan_ended(algos::MotionOutcome outcome, FrontierExplorer& explorer,
                                  const algos::OccupancyGrid& grid, double now_s) {
  has_goal_ = false;
  evaluation_requested_ = true;
  previous_.valid = false;
  // A search begun before the plan ended costs goals against a stale goal: start afresh.
  explorer.abandon_evaluation();
  switch (outcome) {
    case algos::MotionOutcome::reached:
      ++statistics_.goals_reached;
      reached_goal_ = true;
      reached_position_ = explorer.goal().pose.position();
      return false;
    case algos::MotionOutcome::failed_blocked:
    case algos::MotionOutcome::failed_timeout:
    case algos::MotionOutcome::failed_no_progress:
    case algos::MotionOutcome::rejected:
      // A real failure: blacklist the goal until the map around it changes.
      ++statistics_.goals_failed;
      blacklist(explorer, grid, now_s);
      return true;
    default:  // preempted or cancelled: not a failure
      return false;
  }
}

GoalLoopAction FrontierGoalLoop::tick(FrontierExplorer& explorer, const algos::OccupancyGrid& grid,
                                      const Pose2& robot, double now_s, bool may_plan,
                                      std::uint64_t& work_units) {
  if (has_goal_ && !explorer.evaluating() && explorer.committed(robot, previous_))
    return GoalLoopAction::none;  // see the goal through
  ExplorerOutcome result = ExplorerOutcome::not_ready;
  if (explorer.evaluating()) {
    // A sliced evaluation in progress: its search advances by a bounded amount per tick.
    if (!explorer.continue_evaluation(options_.search_expansions_per_tick, work_units, result))
      return GoalLoopAction::none;
  } else {
    if (!may_plan || !(evaluation_requested_ || now_s >= next_evaluation_s_))
      return GoalLoopAction::none;
    evaluation_requested_ = false;
    next_evaluation_s_ = now_s + options_.reevaluation_period_s;
    ++statistics_.evaluations;
    const bool finished =
        explorer.begin_evaluation(grid, robot, previous_, now_s, work_units, result);
    // The first search slice joins the tick that began the evaluation; a full frontier detection
    // begun in it has its first slice in the next tick (the costmap slice was this one's).
    if (!finished &&
        (!explorer.searching() ||
         !explorer.continue_evaluation(options_.search_expansions_per_tick, work_units, result)))
      return GoalLoopAction::none;
  }
  const double match_m = explorer.options().cost.goal_match_tolerance_m;
  switch (result) {
    case ExplorerOutcome::selected: {
      unreachable_count_ = 0;
      // The goal just reached is chosen again: its frontier cannot be seen from there (out of
      // range behind clutter, dark surfaces). Give it up until the map around it changes.
      if (reached_goal_ && !has_goal_ &&
          distance(reached_position_, explorer.goal().pose.position()) <= match_m) {
        reached_goal_ = false;
        blacklist(explorer, grid, now_s);
        evaluation_requested_ = true;  // choose again on the next tick
        return GoalLoopAction::goal_kept;
      }
      reached_goal_ = false;
      // The same goal as the active one (the zeta term's identity): keep the plan running.
      if (has_goal_ && previous_.valid &&
          distance(previous_.viewpoint, explorer.goal().pose.position()) <= match_m)
        return GoalLoopAction::goal_kept;
      // The evaluation began some ticks ago: the path starts where the robot is now.
      explorer.start_path_at(robot.position());
      return GoalLoopAction::send_goal;
    }
    case ExplorerOutcome::no_frontier:
      if (has_goal_) return GoalLoopAction::none;  // finish the current goal first
      return GoalLoopAction::exploration_complete;
    case ExplorerOutcome::unreachable:
      if (has_goal_) return GoalLoopAction::none;
      return ++unreachable_count_ >= options_.unreachable_evaluations_to_end
                 ? GoalLoopAction::frontiers_unreachable
                 : GoalLoopAction::none;
    case ExplorerOutcome::not_ready:
      return GoalLoopAction::none;
  }
  return GoalLoopAction::none;
}

void FrontierGoalLoop::goal_sent(const FrontierExplorer& explorer) {
  if (has_goal_) ++statistics_.goal_switches;
  ++statistics_.goals;
  has_goal_ = true;
  previous_.valid = true;
  previous_.viewpoint = explorer.goal().pose.position();
  previous_.frontier_centroid = explorer.goal_frontier().centroid;
}

void FrontierGoalLoop::goal_refused(FrontierExplorer& explorer, const algos::OccupancyGrid& grid,
                                    double now_s) {
  blacklist(explorer, grid, now_s);
}

}  // namespace sae::fsm
