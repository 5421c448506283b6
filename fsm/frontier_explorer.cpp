#include "fsm/frontier_explorer.hpp"

#include <cmath>

namespace sae::fsm {

const char* to_string(ExplorerOutcome outcome) {
  switch (outcome) {
    case ExplorerOutcome::selected:
      return "selected";
    case ExplorerOutcome::no_frontier:
      return "no_frontier";
    case ExplorerOutcome::unreachable:
      return "unreachable";
    case ExplorerOutcome::not_ready:
      return "not_ready";
  }
  return "?";
}

Status FrontierExplorerOptions::validate() const {
  for (const Status& s : {costmap.validate(), frontiers.validate(), viewpoints.validate(),
                          cost.validate(), blacklist.validate(), search.validate()})
    if (!s) return s.with_context("frontier explorer");
  ValidationReport report("frontier explorer");
  report.require_range("blacklist_radius_m", blacklist_radius_m, 0.05, 5.0, "m");
  report.require_range("path_spacing_m", path_spacing_m, 0.01, 2.0, "m");
  report.require_range("commit_distance_m", commit_distance_m, 0.0, 10.0, "m");
  report.require(max_path_points >= 2 && max_path_points <= 1000000,
                 "max_path_points must be within [2, 1000000]");
  return report.status();
}

std::size_t FrontierExplorer::bytes_required(const FrontierExplorerOptions& o,
                                             const algos::OccupancyGrid& g) {
  const std::size_t cells = g.cell_count();
  return algos::Costmap::bytes_required(o.costmap, g.width(), g.height(), g.resolution_m()) +
         algos::FrontierDetector::bytes_required(o.frontiers, g.width(), g.height()) +
         algos::ViewpointGenerator::bytes_required(o.viewpoints, o.frontiers.max_frontiers,
                                                   g.resolution_m()) +
         algos::GridPlanner::bytes_required(o.search, cells) +
         algos::FrontierSelector::bytes_required(o.cost, o.frontiers.max_frontiers) +
         algos::Blacklist::bytes_required(o.blacklist) +
         o.cost.max_path_cells * sizeof(algos::CellIndex) + o.max_path_points * sizeof(Point2);
}

Status FrontierExplorer::reserve(const FrontierExplorerOptions& o, const algos::OccupancyGrid& g) {
  Status s = o.validate();
  if (!s) return s;
  options_ = o;
  for (const Status& r :
       {costmap_.reserve(o.costmap, g), detector_.reserve(o.frontiers, g.width(), g.height()),
        viewpoint_generator_.reserve(o.viewpoints, o.frontiers.max_frontiers, g.resolution_m()),
        planner_.reserve(o.search, g.cell_count()),
        selector_.reserve(o.cost, o.frontiers.max_frontiers), blacklist_.reserve(o.blacklist)})
    if (!r) return r.with_context("frontier explorer");
  cells_.reserve_capacity(o.cost.max_path_cells);
  path_.reserve_capacity(o.max_path_points);
  return Status::ok();
}

void FrontierExplorer::resample_path() {
  path_.clear();
  path_length_m_ = algos::GridPlanner::path_length_m(cells_, costmap_.resolution_m());
  if (cells_.empty()) return;
  double since = 0.0;
  Point2 last = costmap_.center_of(cells_[0]);
  path_.push_back(last);
  for (std::size_t i = 1; i < cells_.size(); ++i) {
    const Point2 p = costmap_.center_of(cells_[i]);
    since += distance(p, last);
    last = p;
    const bool final_cell = i + 1 == cells_.size();
    if ((since >= options_.path_spacing_m || final_cell) && !path_.full()) {
      path_.push_back(p);
      since = 0.0;
    }
  }
}

bool FrontierExplorer::begin_evaluation(const algos::OccupancyGrid& grid,
                                        const algos::CellBox& changed, const Pose2& robot,
                                        const algos::PreviousGoal& previous, double now_s,
                                        std::uint64_t& work_units, ExplorerOutcome& outcome) {
  outcome = begin(grid, changed, robot, previous, now_s, work_units);
  return !evaluating_;
}

ExplorerOutcome FrontierExplorer::begin(const algos::OccupancyGrid& grid,
                                        const algos::CellBox& changed, const Pose2& robot,
                                        const algos::PreviousGoal& previous, double now_s,
                                        std::uint64_t& work_units) {
  evaluating_ = false;
  if (costmap_.update(grid, changed) != algos::Costmap::BuildResult::built)
    return ExplorerOutcome::not_ready;
  work_units += changed.empty() ? 0
                                : static_cast<std::uint64_t>(changed.max_x - changed.min_x + 1) *
                                      static_cast<std::uint64_t>(changed.max_y - changed.min_y + 1);
  frontier_changes_.include(changed);
  const algos::CellIndex robot_cell = grid.cell_at(robot.position());
  if (!grid.contains(robot_cell)) return ExplorerOutcome::not_ready;
  blacklist_.expire(grid, now_s);
  const algos::FrontierStatus detected = detected_once_
                                             ? detector_.update(grid, robot_cell, frontier_changes_)
                                             : detector_.detect(grid, robot_cell);
  frontier_changes_ = algos::CellBox{};
  detected_once_ = true;
  work_units += detector_.stats().outer_cells + detector_.stats().inner_cells;
  if (detected == algos::FrontierStatus::no_free_start ||
      detected == algos::FrontierStatus::not_reserved ||
      detected == algos::FrontierStatus::size_mismatch)
    return ExplorerOutcome::not_ready;
  if (detector_.frontier_count() == 0) return ExplorerOutcome::no_frontier;
  viewpoint_generator_.generate(grid, costmap_, detector_);
  work_units += viewpoint_generator_.candidates_evaluated();
  // The search reads these members by reference until it finishes.
  robot_ = robot;
  previous_ = previous;
  expansions_before_ = 0;
  selector_.begin(costmap_, planner_, robot_, viewpoint_generator_.viewpoints(), detector_,
                  previous_, blacklist_);
  evaluating_ = true;
  return ExplorerOutcome::not_ready;
}

bool FrontierExplorer::continue_evaluation(std::size_t max_expansions, std::uint64_t& work_units,
                                           ExplorerOutcome& outcome) {
  if (!evaluating_) {
    outcome = ExplorerOutcome::not_ready;
    return true;
  }
  const bool done = selector_.step(max_expansions);
  work_units += planner_.expansions() - expansions_before_;
  expansions_before_ = planner_.expansions();
  if (!done) return false;
  evaluating_ = false;
  outcome = finish();
  return true;
}

ExplorerOutcome FrontierExplorer::finish() {
  selection_ = selector_.result();
  if (selection_.outcome != algos::SelectionOutcome::selected) return ExplorerOutcome::unreachable;
  goal_ = viewpoint_generator_.viewpoints()[selection_.viewpoint_index];
  goal_frontier_ = detector_.frontier(goal_.frontier_index);
  if (planner_.extract_path(goal_.cell, cells_) != algos::PathResult::ok)
    return ExplorerOutcome::unreachable;
  resample_path();
  return ExplorerOutcome::selected;
}

ExplorerOutcome FrontierExplorer::evaluate(const algos::OccupancyGrid& grid,
                                           const algos::CellBox& changed, const Pose2& robot,
                                           const algos::PreviousGoal& previous, double now_s,
                                           std::uint64_t& work_units) {
  ExplorerOutcome outcome = ExplorerOutcome::not_ready;
  if (begin_evaluation(grid, changed, robot, previous, now_s, work_units, outcome)) return outcome;
  while (!continue_evaluation(options_.cost.max_expansions, work_units, outcome)) {
  }
  return outcome;
}

namespace {
algos::CellBox whole(const algos::OccupancyGrid& grid) {
  return algos::CellBox{0, 0, grid.width() - 1, grid.height() - 1};
}
}  // namespace

ExplorerOutcome FrontierExplorer::evaluate(const algos::OccupancyGrid& grid, const Pose2& robot,
                                           const algos::PreviousGoal& previous, double now_s,
                                           std::uint64_t& work_units) {
  return evaluate(grid, whole(grid), robot, previous, now_s, work_units);
}

algos::SearchStatus FrontierExplorer::plan_to(const algos::OccupancyGrid& grid, const Pose2& robot,
                                              Point2 target, std::uint64_t& work_units) {
  return plan_to(grid, whole(grid), robot, target, work_units);
}

algos::SearchStatus FrontierExplorer::plan_to(const algos::OccupancyGrid& grid,
                                              const algos::CellBox& changed, const Pose2& robot,
                                              Point2 target, std::uint64_t& work_units) {
  if (costmap_.update(grid, changed) != algos::Costmap::BuildResult::built)
    return algos::SearchStatus::invalid_endpoint;
  frontier_changes_.include(changed);
  algos::SearchStatus status =
      planner_.begin(costmap_, grid.cell_at(robot.position()), grid.cell_at(target));
  while (status == algos::SearchStatus::running)
    status = planner_.step(options_.cost.max_expansions);
  work_units += planner_.expansions();
  if (status != algos::SearchStatus::found) return status;
  if (planner_.extract_path(grid.cell_at(target), cells_) != algos::PathResult::ok)
    return algos::SearchStatus::capacity_reached;
  resample_path();
  return status;
}

algos::BlacklistAddResult FrontierExplorer::blacklist_goal(const algos::OccupancyGrid& grid,
                                                           Point2 where, double now_s) {
  return blacklist_.add(grid, where, options_.blacklist_radius_m, now_s);
}

}  // namespace sae::fsm
