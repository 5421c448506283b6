#include "algos/planning/frontier_cost.hpp"

#include <algorithm>
#include <cmath>

#include "hal/support/deterministic_math.hpp"
#include "hal/support/enum_name.hpp"

namespace sae::algos {

Status FrontierCostOptions::validate() const {
  ValidationReport report("frontier cost");
  report.require_range("beta_m_per_rad", beta_m_per_rad, 0.0, 100.0, "m/rad");
  report.require_range("zeta_m", zeta_m, 0.0, 1000.0, "m");
  report.require_range("goal_match_tolerance_m", goal_match_tolerance_m, 0.0, 10.0, "m");
  report.require_range("heading_lookahead_m", heading_lookahead_m, 0.0, 10.0, "m");
  report.require(max_expansions >= 1, "max_expansions must be >= 1");
  report.require(max_path_cells >= 2, "max_path_cells must be >= 2");
  return report.status();
}

const char* to_string(CandidateOutcome outcome) {
  return enum_name(outcome,
                   {"selectable", "no_viewpoint", "blacklisted", "no_path", "capacity_reached"});
}

const char* to_string(SelectionOutcome outcome) {
  return enum_name(outcome, {"selected", "no_frontier", "no_valid_viewpoint", "all_blacklisted",
                             "no_path", "capacity_reached", "invalid_robot"});
}

std::size_t FrontierSelector::bytes_required(const FrontierCostOptions& options,
                                             std::size_t max_viewpoints) {
  return FixedVector<CandidateCost>::bytes_for(max_viewpoints) +
         FixedVector<CellIndex>::bytes_for(options.max_path_cells);
}

Status FrontierSelector::reserve(const FrontierCostOptions& options, std::size_t max_viewpoints) {
  const Status valid = options.validate();
  if (!valid) return valid;
  if (max_viewpoints == 0) return Status::error("frontier cost: max_viewpoints must be >= 1");
  options_ = options;
  costs_.reserve_capacity(max_viewpoints);
  path_.reserve_capacity(options.max_path_cells);
  return Status::ok();
}

double FrontierSelector::turn_rad(double robot_yaw_rad, double first_heading_rad,
                                  double last_heading_rad, double viewpoint_yaw_rad) {
  return std::fabs(wrap_angle(first_heading_rad - robot_yaw_rad)) +
         std::fabs(wrap_angle(viewpoint_yaw_rad - last_heading_rad));
}

double FrontierSelector::cost_m(double path_length_m, double turn, int switch_indicator) const {
  return path_length_m + options_.beta_m_per_rad * turn +
         options_.zeta_m * static_cast<double>(switch_indicator);
}

bool FrontierSelector::matches_previous(const PreviousGoal& previous, const Viewpoint& viewpoint,
                                        const Frontier& frontier) const {
  if (!previous.valid) return false;
  const double tol = options_.goal_match_tolerance_m;
  return distance(viewpoint.pose.position(), previous.viewpoint) <= tol ||
         distance(frontier.centroid, previous.frontier_centroid) <= tol;
}

Selection FrontierSelector::select(const Costmap& costmap, GridPlanner& planner, const Pose2& robot,
                                   const FixedVector<Viewpoint>& viewpoints,
                                   const FrontierDetector& detector,
                                   const PreviousGoal& previous_goal, const Blacklist& blacklist) {
  begin(costmap, planner, robot, viewpoints, detector, previous_goal, blacklist);
  while (!step(options_.max_expansions)) {
  }
  return result_;
}

bool FrontierSelector::wanted(const Viewpoint& v) const {
  return v.status == ViewpointStatus::valid && !blacklist_->contains(v.pose.position()) &&
         !blacklist_->contains(detector_->frontier(v.frontier_index).centroid);
}

bool FrontierSelector::all_wanted_settled() const {
  for (const Viewpoint& v : *viewpoints_)
    if (wanted(v) && !planner_->settled(v.cell)) return false;
  return true;
}

void FrontierSelector::begin(const Costmap& costmap, GridPlanner& planner, const Pose2& robot,
                             const FixedVector<Viewpoint>& viewpoints,
                             const FrontierDetector& detector, const PreviousGoal& previous_goal,
                             const Blacklist& blacklist) {
  costs_.clear();
  costmap_ = &costmap;
  planner_ = &planner;
  robot_ = robot;
  viewpoints_ = &viewpoints;
  detector_ = &detector;
  previous_ = previous_goal;
  blacklist_ = &blacklist;
  remaining_ = options_.max_expansions;
  result_ = Selection{};
  done_ = false;
  if (viewpoints.empty()) {
    result_.outcome = SelectionOutcome::no_frontier;
    done_ = true;
    return;
  }
  const CellIndex robot_cell = costmap.cell_at(robot.position());
  if (!std::isfinite(robot.x) || !std::isfinite(robot.y) || !std::isfinite(robot.yaw) ||
      !costmap.contains(robot_cell) ||
      planner.begin_distance_field(costmap, robot_cell) != SearchStatus::running) {
    result_.outcome = SelectionOutcome::invalid_robot;
    done_ = true;
  }
}

bool FrontierSelector::step(std::size_t max_expansions) {
  if (done_) return true;
  // One Dijkstra field for all viewpoints, in slices, until every wanted viewpoint is settled.
  const std::size_t slice = 4096;
  std::size_t budget = max_expansions;
  while (planner_->status() == SearchStatus::running && remaining_ > 0) {
    if (all_wanted_settled()) break;
    if (budget == 0) return false;
    const std::size_t n = std::min(std::min(slice, remaining_), budget);
    planner_->step(n);
    remaining_ -= n;
    budget -= n;
  }
  finish();
  return true;
}

void FrontierSelector::finish() {
  const Costmap& costmap = *costmap_;
  GridPlanner& planner = *planner_;
  const Pose2& robot = robot_;
  const FixedVector<Viewpoint>& viewpoints = *viewpoints_;
  const FrontierDetector& detector = *detector_;
  const PreviousGoal& previous_goal = previous_;
  Selection& result = result_;
  done_ = true;
  const bool search_complete = planner.status() == SearchStatus::found;

  bool any_valid = false, any_unblocked = false, any_capacity = false, any_selectable = false;
  double best_cost = 0.0;
  std::size_t best_index = 0;
  const Point2 r = robot.position();
  for (std::size_t i = 0; i < viewpoints.size(); ++i) {
    const Viewpoint& v = viewpoints[i];
    CandidateCost c;
    c.viewpoint_index = i;
    if (v.status != ViewpointStatus::valid) {
      c.outcome = CandidateOutcome::no_viewpoint;
    } else if (!wanted(v)) {
      any_valid = true;
      c.outcome = CandidateOutcome::blacklisted;
    } else {
      any_valid = any_unblocked = true;
      if (!planner.settled(v.cell)) {
        c.outcome =
            search_complete ? CandidateOutcome::no_path : CandidateOutcome::capacity_reached;
      } else if (planner.extract_path(v.cell, path_) != PathResult::ok) {
        c.outcome = CandidateOutcome::capacity_reached;
      } else {
        c.outcome = CandidateOutcome::selectable;
        c.path_length_m = GridPlanner::path_length_m(path_, costmap.resolution_m());
        const Point2 vp = v.pose.position();
        const double lookahead = options_.heading_lookahead_m;
        // h_first: robot to the first path cell at least one lookahead away (else the last).
        Point2 ahead = costmap.center_of(path_[path_.size() - 1]);
        for (std::size_t k = 1; k < path_.size(); ++k) {
          const Point2 q = costmap.center_of(path_[k]);
          if (distance(r, q) >= lookahead) {
            ahead = q;
            break;
          }
        }
        // h_last: from the last path cell at least one lookahead before the viewpoint (else
        // the robot position) to the viewpoint.
        Point2 behind = r;
        for (std::size_t k = path_.size() - 1; k-- > 0;) {
          const Point2 q = costmap.center_of(path_[k]);
          if (distance(q, vp) >= lookahead) {
            behind = q;
            break;
          }
        }
        const bool first_ok = distance(r, ahead) > 1e-9;
        const bool last_ok = distance(behind, vp) > 1e-9;
        c.first_heading_rad = first_ok ? sae::atan2(ahead.y - r.y, ahead.x - r.x) : robot.yaw;
        c.last_heading_rad =
            last_ok ? sae::atan2(vp.y - behind.y, vp.x - behind.x) : c.first_heading_rad;
        c.turn_rad = turn_rad(robot.yaw, c.first_heading_rad, c.last_heading_rad, v.pose.yaw);
        c.switch_indicator =
            matches_previous(previous_goal, v, detector.frontier(v.frontier_index)) ? 0 : 1;
        c.cost_m = cost_m(c.path_length_m, c.turn_rad, c.switch_indicator);
        if (!any_selectable || c.cost_m < best_cost) {
          any_selectable = true;
          best_cost = c.cost_m;
          best_index = i;
        }
      }
      if (c.outcome == CandidateOutcome::capacity_reached) any_capacity = true;
    }
    costs_.push_back(c);
  }
  if (any_selectable) {
    result.outcome = SelectionOutcome::selected;
    result.viewpoint_index = best_index;
    result.cost_m = best_cost;
  } else if (!any_valid) {
    result.outcome = SelectionOutcome::no_valid_viewpoint;
  } else if (!any_unblocked) {
    result.outcome = SelectionOutcome::all_blacklisted;
  } else if (any_capacity) {
    result.outcome = SelectionOutcome::capacity_reached;
  } else {
    result.outcome = SelectionOutcome::no_path;
  }
}

}  // namespace sae::algos
