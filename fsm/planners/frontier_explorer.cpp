#include "fsm/planners/frontier_explorer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "hal/support/enum_name.hpp"

namespace sae::fsm {

const char* to_string(ExplorerOutcome outcome) {
  return enum_name(outcome, {"selected", "no_frontier", "unreachable", "not_ready"});
}

Status FrontierExplorerOptions::validate() const {
  for (const Status& s : {costmap.validate(), frontiers.validate(), viewpoints.validate(),
                          cost.validate(), blacklist.validate(), search.validate()})
    if (!s) return s.with_context("frontier explorer");
  ValidationReport report("frontier explorer");
  report.require_range("blacklist_radius_m", blacklist_radius_m, 0.05, 5.0, "m");
  report.require_range("path_spacing_m", path_spacing_m, 0.01, 2.0, "m");
  report.require_range("commit_distance_m", commit_distance_m, 0.0, 10.0, "m");
  report.require_range("escape_radius_m", escape_radius_m, 0.0, 3.0, "m");
  report.require(std::isfinite(relaxed_margin_m) && relaxed_margin_m <= costmap.inflation_margin_m,
                 "relaxed_margin_m must be at most costmap.inflation_margin_m (negative: off)");
  const auto whole = ValidationReport::Numbers::whole;
  report.require_range("costmap_cells_per_step", costmap_cells_per_step, 1000, 1e9, "cells", whole);
  report.require_range("frontier_cells_per_step", frontier_cells_per_step, 100, 1e9, "cells",
                       whole);
  report.require_range("max_path_points", max_path_points, 2, 1000000, "", whole);
  return report.status();
}

namespace {
int escape_half_window(const FrontierExplorerOptions& o, double resolution_m) {
  return resolution_m > 0.0 ? static_cast<int>(std::ceil(o.escape_radius_m / resolution_m)) : 0;
}
std::size_t escape_bytes(const FrontierExplorerOptions& o, double resolution_m) {
  const auto side = static_cast<std::size_t>(2 * escape_half_window(o, resolution_m) + 1);
  const std::size_t cells = side * side;
  return cells * (sizeof(std::int8_t) + sizeof(std::uint32_t) + sizeof(algos::CellIndex));
}
constexpr int kEscapeDx[8] = {1, -1, 0, 0, 1, -1, 1, -1};
constexpr int kEscapeDy[8] = {0, 0, 1, -1, 1, 1, -1, -1};
}  // namespace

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
         o.cost.max_path_cells * sizeof(algos::CellIndex) + o.max_path_points * sizeof(Point2) +
         escape_bytes(o, g.resolution_m());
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
  const int side = 2 * escape_half_window(o, g.resolution_m()) + 1;
  const auto window = static_cast<std::size_t>(side) * static_cast<std::size_t>(side);
  escape_parent_.reserve_capacity(window);
  escape_queue_.reserve_capacity(window);
  escape_cells_.reserve_capacity(window);
  return Status::ok();
}

algos::CellIndex FrontierExplorer::search_start(algos::CellIndex robot_cell) {
  escape_cells_.clear();
  escape_queue_.clear();  // its size is the work of this call
  if (options_.escape_radius_m <= 0.0 || !costmap_.contains(robot_cell) ||
      !costmap_.lethal(robot_cell))
    return robot_cell;
  for (int d = 0; d < 8; ++d)
    if (!costmap_.lethal({robot_cell.x + kEscapeDx[d], robot_cell.y + kEscapeDy[d]}))
      return robot_cell;  // A* steps out by itself
  // Breadth-first over the window: the first non-lethal cell is the nearest way out in steps.
  const int half = escape_half_window(options_, costmap_.resolution_m());
  const int side = 2 * half + 1;
  escape_parent_.clear();
  escape_parent_.resize(static_cast<std::size_t>(side) * static_cast<std::size_t>(side), -1);
  escape_queue_.clear();
  const auto local = [&](algos::CellIndex c) {
    return static_cast<std::uint32_t>((c.y - robot_cell.y + half) * side +
                                      (c.x - robot_cell.x + half));
  };
  const auto cell_of = [&](std::uint32_t i) {
    return algos::CellIndex{
        robot_cell.x - half + static_cast<int>(i % static_cast<std::uint32_t>(side)),
        robot_cell.y - half + static_cast<int>(i / static_cast<std::uint32_t>(side))};
  };
  const double fits_m = options_.costmap.footprint_radius_m;
  escape_parent_[local(robot_cell)] = 8;  // the root
  escape_queue_.push_back(local(robot_cell));
  for (std::size_t head = 0; head < escape_queue_.size(); ++head) {
    const algos::CellIndex c = cell_of(escape_queue_[head]);
    for (int d = 0; d < 8; ++d) {
      const algos::CellIndex n{c.x + kEscapeDx[d], c.y + kEscapeDy[d]};
      if (std::abs(n.x - robot_cell.x) > half || std::abs(n.y - robot_cell.y) > half ||
          !costmap_.contains(n))
        continue;
      const std::uint32_t ni = local(n);
      if (escape_parent_[ni] != -1) continue;
      if (costmap_.lethal(n) && costmap_.obstacle_distance_m(n) < fits_m) continue;
      escape_parent_[ni] = static_cast<std::int8_t>(d);
      if (!costmap_.lethal(n)) {
        // Walk back to the robot: the way out, robot cell first, n excluded.
        algos::CellIndex at = c;
        while (!(at == robot_cell)) {
          escape_cells_.push_back(at);
          const int back = escape_parent_[local(at)];
          at = {at.x - kEscapeDx[back], at.y - kEscapeDy[back]};
        }
        escape_cells_.push_back(robot_cell);
        std::reverse(escape_cells_.begin(), escape_cells_.end());
        ++escapes_;
        return n;
      }
      escape_queue_.push_back(ni);
    }
  }
  return robot_cell;  // no way out: the search fails as before
}

bool FrontierExplorer::prepend_escape() {
  const std::size_t k = escape_cells_.size();
  if (k == 0) return true;
  const std::size_t n = cells_.size();
  if (!cells_.resize(n + k)) return false;
  for (std::size_t i = n; i-- > 0;) cells_[i + k] = cells_[i];
  for (std::size_t i = 0; i < k; ++i) cells_[i] = escape_cells_[i];
  return true;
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

void FrontierExplorer::start_path_at(Point2 robot) {
  if (path_.size() < 2) return;
  const double reach_m = distance(robot, path_[0]) + options_.path_spacing_m;
  std::size_t nearest = 0;
  double nearest_m = distance(robot, path_[0]);
  double along_m = 0.0;
  for (std::size_t i = 1; i + 1 < path_.size(); ++i) {
    along_m += distance(path_[i], path_[i - 1]);
    if (along_m > reach_m) break;
    const double d = distance(robot, path_[i]);
    if (d < nearest_m) {
      nearest_m = d;
      nearest = i;
    }
  }
  if (nearest == 0) return;
  for (std::size_t i = nearest; i < path_.size(); ++i) path_[i - nearest] = path_[i];
  path_.resize(path_.size() - nearest);
}

bool FrontierExplorer::begin_evaluation(const algos::OccupancyGrid& grid,
                                        const algos::CellBox& changed, const Pose2& robot,
                                        const algos::PreviousGoal& previous, double now_s,
                                        std::uint64_t& work_units, ExplorerOutcome& outcome) {
  outcome = begin(grid, changed, robot, previous, now_s, work_units);
  return !evaluating_;
}

bool FrontierExplorer::begin_evaluation(const algos::OccupancyGrid& grid, const Pose2& robot,
                                        const algos::PreviousGoal& previous, double now_s,
                                        std::uint64_t& work_units, ExplorerOutcome& outcome) {
  return begin_evaluation(grid, algos::CellBox{}, robot, previous, now_s, work_units, outcome);
}

ExplorerOutcome FrontierExplorer::begin(const algos::OccupancyGrid& grid,
                                        const algos::CellBox& given, const Pose2& robot,
                                        const algos::PreviousGoal& previous, double now_s,
                                        std::uint64_t& work_units) {
  abandon_evaluation();  // a new evaluation replaces one in progress
  abandon_plan();        // and a plan (the costmap is left consistent)
  algos::CellBox changed = given;
  changed.include(noted_changes_);
  noted_changes_ = algos::CellBox{};
  if (costmap_.begin_update(grid, changed) != algos::Costmap::BuildResult::built)
    return ExplorerOutcome::not_ready;
  frontier_changes_.include(changed);
  // The inputs are kept for the stages after the costmap (the grid is the snapshot's, which
  // outlives the evaluation; changes made to it meanwhile reach the next one).
  grid_ = &grid;
  evaluation_changes_ = changed;
  robot_ = robot;
  previous_ = previous;
  evaluation_now_s_ = now_s;
  evaluating_ = true;
  searching_ = false;
  if (!costmap_.step_update(grid, options_.costmap_cells_per_step, work_units))
    return ExplorerOutcome::not_ready;
  return after_costmap(work_units);
}

void FrontierExplorer::abandon_evaluation() {
  // A costmap update left half done: its box goes back to the noted changes, so the next update
  // (of an evaluation or a plan) recomputes every cost it reaches.
  if (evaluating_ && !searching_ && !detecting_ && !viewpoints_pending_)
    noted_changes_.include(evaluation_changes_);
  evaluating_ = false;
  searching_ = false;
  detecting_ = false;
  viewpoints_pending_ = false;
}

ExplorerOutcome FrontierExplorer::after_costmap(std::uint64_t& work_units) {
  const algos::OccupancyGrid& grid = *grid_;
  evaluating_ = false;
  const algos::CellIndex robot_cell = grid.cell_at(robot_.position());
  if (!grid.contains(robot_cell)) return ExplorerOutcome::not_ready;
  blacklist_.expire(grid, evaluation_now_s_);
  ExplorerOutcome outcome = ExplorerOutcome::not_ready;
  if (detector_.detecting()) {
    // A detection an abandoned evaluation began goes on; the changes noted since wait for the
    // next update.
    evaluating_ = true;
    detecting_ = true;
    step_frontiers(work_units, outcome);
    return outcome;
  }
  algos::FrontierStatus detected = algos::FrontierStatus::ok;
  const bool done = detected_once_
                        ? detector_.begin_update(grid, robot_cell, frontier_changes_, detected)
                        : detector_.begin_detect(grid, robot_cell, detected);
  frontier_changes_ = algos::CellBox{};
  detected_once_ = true;
  const algos::FrontierStats& stats = detector_.stats();
  work_units += stats.split_check_cells + (done ? stats.outer_cells + stats.inner_cells : 0);
  if (!done) {
    // A full detection: its first slice is this call's, the others come in the next calls.
    evaluating_ = true;
    detecting_ = true;
    step_frontiers(work_units, outcome);
    return outcome;
  }
  return after_frontiers(detected, work_units);
}

bool FrontierExplorer::step_frontiers(std::uint64_t& work_units, ExplorerOutcome& outcome) {
  const std::uint64_t before = work_units;
  algos::FrontierStatus detected = algos::FrontierStatus::ok;
  if (!detector_.step(*grid_, options_.frontier_cells_per_step, work_units, detected)) return false;
  detecting_ = false;
  if (work_units - before >= options_.frontier_cells_per_step / 2) {
    // The detection's last slice was a large one: the viewpoints come in the next call.
    viewpoints_pending_ = true;
    detection_status_ = detected;
    return false;
  }
  evaluating_ = false;
  outcome = after_frontiers(detected, work_units);
  return !evaluating_;
}

ExplorerOutcome FrontierExplorer::after_frontiers(algos::FrontierStatus detected,
                                                  std::uint64_t& work_units) {
  const algos::OccupancyGrid& grid = *grid_;
  evaluating_ = false;
  if (detected == algos::FrontierStatus::no_free_start ||
      detected == algos::FrontierStatus::not_reserved ||
      detected == algos::FrontierStatus::size_mismatch)
    return ExplorerOutcome::not_ready;
  if (detector_.frontier_count() == 0) return ExplorerOutcome::no_frontier;
  viewpoint_generator_.generate(grid, costmap_, detector_);
  work_units += viewpoint_generator_.candidates_evaluated();
  // The search reads these members by reference until it finishes.
  const algos::CellIndex start = search_start(costmap_.cell_at(robot_.position()));
  work_units += escape_queue_.size();
  if (!escape_cells_.empty()) {
    const Point2 p = costmap_.center_of(start);
    robot_.x = p.x;
    robot_.y = p.y;
  }
  expansions_before_ = 0;
  selector_.begin(costmap_, planner_, robot_, viewpoint_generator_.viewpoints(), detector_,
                  previous_, blacklist_);
  evaluating_ = true;
  searching_ = true;
  return ExplorerOutcome::not_ready;
}

bool FrontierExplorer::continue_evaluation(std::size_t max_expansions, std::uint64_t& work_units,
                                           ExplorerOutcome& outcome) {
  if (!evaluating_) {
    outcome = ExplorerOutcome::not_ready;
    return true;
  }
  if (viewpoints_pending_) {
    viewpoints_pending_ = false;
    outcome = after_frontiers(detection_status_, work_units);
    return !evaluating_;
  }
  if (detecting_) return step_frontiers(work_units, outcome);
  if (!searching_) {
    // The costmap update is still running: one slice of it is this call's work.
    if (!costmap_.step_update(*grid_, options_.costmap_cells_per_step, work_units)) return false;
    outcome = after_costmap(work_units);
    return !evaluating_;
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
  if (planner_.extract_path(goal_.cell, cells_) != algos::PathResult::ok || !prepend_escape())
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
                                              const algos::CellBox& given, const Pose2& robot,
                                              Point2 target, std::uint64_t& work_units) {
  note_changes(given);
  algos::SearchStatus status = algos::SearchStatus::idle;
  if (begin_plan(grid, robot, target, options_.cost.max_expansions, work_units, status))
    return status;
  while (!continue_plan(options_.cost.max_expansions, work_units, status)) {
  }
  return status;
}

bool FrontierExplorer::begin_plan(const algos::OccupancyGrid& grid, const Pose2& robot,
                                  Point2 target, std::size_t max_expansions,
                                  std::uint64_t& work_units, algos::SearchStatus& status) {
  // A plan preempts an evaluation in progress; every update takes all the noted changes.
  abandon_evaluation();
  abandon_plan();
  const algos::CellBox changed = noted_changes_;
  noted_changes_ = algos::CellBox{};
  if (costmap_.begin_update(grid, changed) != algos::Costmap::BuildResult::built) {
    status = algos::SearchStatus::invalid_endpoint;
    return true;
  }
  plan_grid_ = &grid;
  plan_robot_ = robot;
  plan_target_ = target;
  plan_changes_ = changed;
  plan_result_ = algos::SearchStatus::idle;
  plan_stage_ = PlanStage::update;
  return continue_plan(max_expansions, work_units, status);
}

void FrontierExplorer::abandon_plan() {
  switch (plan_stage_) {
    case PlanStage::idle:
    case PlanStage::search:
      break;
    case PlanStage::update:
      // Its box goes back to the noted changes: the next update recomputes every cost it reaches.
      noted_changes_.include(plan_changes_);
      break;
    case PlanStage::relaxed_update:
    case PlanStage::relaxed_search:
    case PlanStage::restore_update:
      // The costs are relaxed or half rebuilt: the next update rebuilds them all.
      costmap_.set_inflation_margin_m(options_.costmap.inflation_margin_m);
      costmap_.invalidate();
      break;
  }
  plan_stage_ = PlanStage::idle;
}

bool FrontierExplorer::start_plan_search(std::uint64_t& work_units, algos::SearchStatus& status) {
  const algos::CellIndex start = search_start(plan_grid_->cell_at(plan_robot_.position()));
  work_units += escape_queue_.size();
  plan_expansions_before_ = 0;
  status = planner_.begin(costmap_, start, plan_grid_->cell_at(plan_target_));
  return status != algos::SearchStatus::running;
}

algos::SearchStatus FrontierExplorer::finish_plan_search(algos::SearchStatus status) {
  if (status != algos::SearchStatus::found) return status;
  if (planner_.extract_path(plan_grid_->cell_at(plan_target_), cells_) != algos::PathResult::ok ||
      !prepend_escape())
    return algos::SearchStatus::capacity_reached;
  resample_path();
  return status;
}

bool FrontierExplorer::start_rebuild(PlanStage stage) {
  if (costmap_.begin_update(*plan_grid_, whole(*plan_grid_)) != algos::Costmap::BuildResult::built)
    return false;
  plan_stage_ = stage;
  return true;
}

bool FrontierExplorer::search_ended(algos::SearchStatus status, algos::SearchStatus& out) {
  if (plan_stage_ == PlanStage::search) {
    status = finish_plan_search(status);
    if (status == algos::SearchStatus::no_path && options_.relaxed_margin_m >= 0.0 &&
        options_.relaxed_margin_m < options_.costmap.inflation_margin_m &&
        costmap_.set_inflation_margin_m(options_.relaxed_margin_m)) {
      // Recovery: the same search with the inflation margin shrunk (the bare footprint at 0). A
      // gap a loop correction narrowed, or a spot the robot was driven into, can be passable for
      // the footprint although the margin closes it. The motion planner still checks the live
      // scan. The costmap is rebuilt twice, in slices; only a failed plan pays it.
      plan_result_ = status;
      if (start_rebuild(PlanStage::relaxed_update)) return false;
      costmap_.set_inflation_margin_m(options_.costmap.inflation_margin_m);
      costmap_.invalidate();
    }
    plan_stage_ = PlanStage::idle;
    out = status;
    return true;
  }
  // The relaxed search: its result stands once the margin is restored.
  status = finish_plan_search(status);
  if (status == algos::SearchStatus::found) ++relaxed_plans_;
  plan_result_ = status;
  costmap_.set_inflation_margin_m(options_.costmap.inflation_margin_m);
  if (start_rebuild(PlanStage::restore_update)) return false;
  costmap_.invalidate();
  plan_stage_ = PlanStage::idle;
  out = status;
  return true;
}

bool FrontierExplorer::continue_plan(std::size_t max_expansions, std::uint64_t& work_units,
                                     algos::SearchStatus& status) {
  switch (plan_stage_) {
    case PlanStage::idle:
      status = algos::SearchStatus::idle;
      return true;
    case PlanStage::update:
    case PlanStage::relaxed_update:
    case PlanStage::restore_update: {
      const std::uint64_t before = work_units;
      if (!costmap_.step_update(*plan_grid_, options_.costmap_cells_per_step, work_units))
        return false;
      if (plan_stage_ == PlanStage::restore_update) {
        plan_stage_ = PlanStage::idle;
        status = plan_result_;
        return true;
      }
      if (plan_stage_ == PlanStage::update) frontier_changes_.include(plan_changes_);
      plan_stage_ =
          plan_stage_ == PlanStage::update ? PlanStage::search : PlanStage::relaxed_search;
      algos::SearchStatus s = algos::SearchStatus::idle;
      if (start_plan_search(work_units, s)) return search_ended(s, status);
      // What the update left of this call's max_expansions goes to the search (a plan after a
      // small update, the usual case, ends in the call that begins it).
      const std::uint64_t used = work_units - before;
      if (used >= max_expansions) return false;
      return continue_plan(max_expansions - static_cast<std::size_t>(used), work_units, status);
    }
    case PlanStage::search:
    case PlanStage::relaxed_search: {
      const algos::SearchStatus s = planner_.step(max_expansions);
      work_units += planner_.expansions() - plan_expansions_before_;
      plan_expansions_before_ = planner_.expansions();
      if (s == algos::SearchStatus::running) return false;
      return search_ended(s, status);
    }
  }
  return true;
}

algos::BlacklistAddResult FrontierExplorer::blacklist_goal(const algos::OccupancyGrid& grid,
                                                           Point2 where, double now_s) {
  return blacklist_.add(grid, where, options_.blacklist_radius_m, now_s);
}

}  // namespace sae::fsm
