#include "fsm/missions/navigate_mission.hpp"

#include <cmath>

namespace sae::fsm {

namespace {
using algos::MotionOutcome;

HsmOptions machine_options() { return mission_machine_options(3); }
}  // namespace

Status NavigateOptions::validate() const {
  ValidationReport report("navigate");
  if (Status s = explorer.validate(); !s) report.require(false, s.message());
  const auto whole = ValidationReport::Numbers::whole;
  report.require_at_least("navigate.search_expansions_per_tick", search_expansions_per_tick, 1,
                          "cells", whole);
  report.require_range("navigate.max_goals", max_goals, 1, 100000, "goals", whole);
  report.require_range("navigate.goal_tolerance_m", goal_tolerance_m, 0.01, 2.0, "m");
  report.require_range("navigate.home_tolerance_m", home_tolerance_m, 0.01, 2.0, "m");
  report.require_range("navigate.home_yaw_tolerance_rad", home_yaw_tolerance_rad, 0.01, 3.2, "rad");
  report.require_range("navigate.snap_radius_m", snap_radius_m, 0.0, 5.0, "m");
  report.require_range("navigate.settle_s", settle_s, 0.0, 60.0, "s");
  report.require_range("navigate.reapproach_margin_m", reapproach_margin_m, 0.0, 5.0, "m");
  report.require_at_least("navigate.max_reapproaches", max_reapproaches, 0, "", whole);
  report.require_at_least("navigate.max_leg_attempts", max_leg_attempts, 1, "", whole);
  report.require_at_least("navigate.max_home_attempts", max_home_attempts, 1, "", whole);
  report.require_at_least("navigate.max_consecutive_motion_failures",
                          max_consecutive_motion_failures, 1, "", whole);
  report.require_at_least("navigate.max_consecutive_invalid_inputs", max_consecutive_invalid_inputs,
                          1, "ticks", whole);
  report.require_range("navigate.recovery_rotation_rad", recovery_rotation_rad, 0.1, 8.0 * kPi,
                       "rad");
  report.require_range("navigate.rotation_rate_rad_s", rotation_rate_rad_s, 0.05, 3.0, "rad/s");
  report.require_range("navigate.max_steps_per_tick", max_steps_per_tick, 1, 16, "", whole);
  report.require_at_least("navigate.transition_log_capacity", transition_log_capacity, 1, "entries",
                          whole);
  return report.status();
}

const StateSpec NavigateMission::kStates[kStateCount] = {
    {"navigation", kTop, kToGoal, &member_handler<&NavigateMission::navigation>},
    {"to_goal", kNavigation, kNoInitial, &member_handler<&NavigateMission::to_goal>},
    {"settle", kNavigation, kNoInitial, &member_handler<&NavigateMission::settle>},
    {"recover", kNavigation, kNoInitial, &member_handler<&NavigateMission::recover>},
    {"return_home", kNavigation, kNoInitial, &member_handler<&NavigateMission::return_home>},
    {"done", kTop, kNoInitial, &member_handler<&NavigateMission::done>},
    {"fault", kTop, kSafeStop, &member_handler<&NavigateMission::fault>},
    {"safe_stop", kFault, kNoInitial, &member_handler<&NavigateMission::safe_stop>},
};

NavigateMission::NavigateMission()
    : MissionMachine(kStates, kStateCount, kNavigation, machine_options()) {}

std::size_t NavigateMission::bytes_required(const NavigateOptions& o,
                                            const algos::OccupancyGrid& g) {
  return FrontierExplorer::bytes_required(o.explorer, g) +
         ReachableCells::bytes_required(g.cell_count()) +
         machine_bytes(machine_options(), o.transition_log_capacity, o.explorer.max_path_points) +
         FixedVector<Pose2>::bytes_for(o.max_goals) +
         FixedVector<NavigateGoalRecord>::bytes_for(o.max_goals + 1);
}

Status NavigateMission::reserve(const NavigateOptions& options,
                                const algos::OccupancyGrid& geometry) {
  Status s = options.validate();
  if (!s) return s;
  if (geometry.cell_count() == 0)
    return Status::error("navigate mission: the snapshot geometry grid is empty");
  if (bytes_ != 0) return Status::error("navigate mission: reserve() called twice");
  options_ = options;
  s = explorer_.reserve(options.explorer, geometry);
  if (!s) return s.with_context("navigate mission");
  s = reachable_.reserve(geometry.cell_count());
  if (!s) return s.with_context("navigate mission");
  goals_.reserve_capacity(options.max_goals);
  records_.reserve_capacity(options.max_goals + 1);
  bytes_ = bytes_required(options, geometry);
  s = start_machine(
      Frame{kDone, kFault, options.max_steps_per_tick, options.max_consecutive_invalid_inputs,
            options.transition_log_capacity, options.explorer.max_path_points},
      geometry);
  if (!s) return s.with_context("navigate mission");
  return Status::ok();
}

Status NavigateMission::set_goals(const Pose2* goals, std::size_t count) {
  if (bytes_ == 0) return Status::error("navigate mission: set_goals() before reserve()");
  if (started_) return Status::error("navigate mission: set_goals() after the first tick");
  if (count > goals_.capacity())
    return Status::error("navigate mission: " + std::to_string(count) +
                         " goals exceed navigate.max_goals (" + std::to_string(goals_.capacity()) +
                         ")");
  goals_.clear();
  for (std::size_t i = 0; i < count; ++i) {
    if (!std::isfinite(goals[i].x) || !std::isfinite(goals[i].y) || !std::isfinite(goals[i].yaw))
      return Status::error("navigate mission: goal " + std::to_string(i) + " is not finite");
    goals_.push_back(goals[i]);
  }
  return Status::ok();
}

void NavigateMission::before_steps() {
  if (machine_.is_in(kRecover)) ++statistics_.recovery_ticks;
}

// --- steps -------------------------------------------------------------------------------------

void NavigateMission::begin_step() {
  travel_.abandon(explorer_);
  reset_plan_step();
}

NavigateMission::StepResult NavigateMission::step_plan_ended(MotionOutcome outcome, bool rotation) {
  if (outcome == MotionOutcome::reached) {
    if (rotation)
      rotation_sign_ = -rotation_sign_;
    else
      consecutive_failures_ = 0;
    return StepResult::done;
  }
  if (is_motion_failure(outcome)) {
    ++statistics_.motion_failures;
    ++consecutive_failures_;
    if (rotation) rotation_sign_ = -rotation_sign_;
    return StepResult::failed;
  }
  need_plan_ = true;  // preempted or cancelled by someone else: not a failure
  return StepResult::running;
}

bool NavigateMission::leg_boundary(const Event& e) {
  if (e.signal == kSignalEntry) begin_step();
  if (e.signal == kSignalExit) travel_.abandon(explorer_);
  return e.signal == kSignalEntry || e.signal == kSignalExit;
}

NavigateMission::StepResult NavigateMission::travel_tick(Point2 target, double yaw_rad,
                                                         double tolerance_m,
                                                         std::uint32_t planner_id) {
  TravelSlice slice;
  slice.max_expansions = options_.search_expansions_per_tick;
  slice.max_cells = options_.explorer.costmap_cells_per_step;
  const TravelPlanner::Progress progress =
      step_travel_plan(target, options_.snap_radius_m, reachable_, slice, statistics_.work_units);
  if (progress == TravelPlanner::Progress::running) return StepResult::running;
  bool sent = false;
  if (progress == TravelPlanner::Progress::found) {
    explorer_.start_path_at(input_->pose.position());
    set_path_plan(true, yaw_rad, tolerance_m, options_.home_yaw_tolerance_rad, planner_id);
    sent = !plan_.path.empty() && send_plan();
  }
  if (!sent) {
    travel_plan_failed();
    if (active_plan_id_ == 0) motion_->cancel();
    return StepResult::failed;
  }
  need_plan_ = false;
  return StepResult::running;
}

NavigateMission::StepResult NavigateMission::travel_event(const Event& e, Point2 target,
                                                          double yaw_rad, double tolerance_m,
                                                          std::uint32_t planner_id, bool& handled) {
  handled = e.signal == kPlanEnded || e.signal == kTick;
  if (e.signal == kPlanEnded) return step_plan_ended(plan_outcome(e), false);
  if (e.signal == kTick) return travel_tick(target, yaw_rad, tolerance_m, planner_id);
  return StepResult::running;
}

NavigateMission::StepResult NavigateMission::rotation_event(const Event& e, bool& handled) {
  handled = e.signal == kPlanEnded || e.signal == kTick;
  if (e.signal == kPlanEnded) return step_plan_ended(plan_outcome(e), true);
  // Alternate directions, as the SAE mission's turns: a gyro scale error cancels between turns.
  if (e.signal == kTick && need_plan_)
    send_rotation(options_.recovery_rotation_rad, options_.rotation_rate_rad_s, 0.1,
                  kNavigatePlannerRecovery);
  return StepResult::running;
}

// --- states ------------------------------------------------------------------------------------

Reply NavigateMission::navigation(const Event& e) {
  if (e.signal == kFaultSignal) return Reply::transition_to(kSafeStop, fault_reason_);
  if ((e.signal == kTick || e.signal == kPlanEnded) &&
      consecutive_failures_ >= options_.max_consecutive_motion_failures) {
    fault_reason_ = "repeated motion failures";
    return Reply::transition_to(kSafeStop, "repeated motion failures");
  }
  return Reply::unhandled();
}

Reply NavigateMission::next_goal(const char* next_reason, const char* home_reason) {
  leg_failures_ = 0;
  reapproaches_ = 0;
  ++goal_;
  if (goal_ < goals_.size()) return Reply::transition_to(kToGoal, next_reason);
  return Reply::transition_to(kReturnHome, home_reason);
}

Reply NavigateMission::to_goal(const Event& e) {
  if (leg_boundary(e)) return Reply::handled();
  if (e.signal == kTick && goal_ >= goals_.size())
    return Reply::transition_to(kReturnHome, "no goals: return home");
  if (goal_ >= goals_.size()) return Reply::unhandled();
  const Pose2& goal = goals_[goal_];
  bool handled = false;
  const StepResult r = travel_event(e, goal.position(), goal.yaw, options_.goal_tolerance_m,
                                    kNavigatePlannerGoal, handled);
  if (!handled) return Reply::unhandled();
  if (r == StepResult::running) return Reply::handled();
  if (r == StepResult::done) return Reply::transition_to(kSettle, "at the goal: settle");
  NavigateGoalRecord record;
  record.goal = static_cast<std::uint32_t>(goal_);
  record.time_ns = input_->now_ns;
  if (consecutive_failures_ >= options_.max_consecutive_motion_failures) return Reply::unhandled();
  if (++leg_failures_ < options_.max_leg_attempts)
    return Reply::transition_to(kRecover, "leg failed: recovery turn");
  record.outcome = GoalOutcome::abandoned;
  record.attempts = static_cast<std::uint32_t>(leg_failures_);
  records_.push_back(record);
  ++statistics_.goals_abandoned;
  return next_goal("goal abandoned: next goal", "last goal abandoned: return home");
}

Reply NavigateMission::settle(const Event& e) {
  if (e.signal == kSignalEntry) {
    settle_start_ns_ = input_ != nullptr ? input_->now_ns : 0;
    return Reply::handled();
  }
  if (e.signal != kTick) return Reply::unhandled();
  if (hal::to_seconds(input_->now_ns - settle_start_ns_) < options_.settle_s)
    return Reply::handled();
  const bool home = goal_ >= goals_.size();
  const Point2 target = home ? Point2{0.0, 0.0} : goals_[goal_].position();
  const double tolerance_m = home ? options_.home_tolerance_m : options_.goal_tolerance_m;
  const double off_m = length(input_->pose.x - target.x, input_->pose.y - target.y);
  if (off_m > tolerance_m + options_.reapproach_margin_m &&
      reapproaches_ < options_.max_reapproaches) {
    ++reapproaches_;
    ++statistics_.reapproaches;
    return Reply::transition_to(home ? kReturnHome : kToGoal,
                                "relocalised off the goal: approach again");
  }
  if (home) {
    statistics_.home_reached = true;
    return Reply::transition_to(kDone, "home reached");
  }
  NavigateGoalRecord record;
  record.goal = static_cast<std::uint32_t>(goal_);
  record.time_ns = input_->now_ns;
  record.outcome = GoalOutcome::reached;
  record.attempts = static_cast<std::uint32_t>(leg_failures_ + 1);
  records_.push_back(record);
  ++statistics_.goals_reached;
  return next_goal("settled at the goal: next goal", "settled at the last goal: return home");
}

Reply NavigateMission::recover(const Event& e) {
  if (e.signal == kSignalEntry) {
    begin_step();
    ++statistics_.recoveries;
    return Reply::handled();
  }
  bool handled = false;
  const StepResult r = rotation_event(e, handled);
  if (!handled) return Reply::unhandled();
  if (r == StepResult::running) return Reply::handled();
  if (consecutive_failures_ >= options_.max_consecutive_motion_failures) return Reply::unhandled();
  const StateId back = goal_ < goals_.size() ? kToGoal : kReturnHome;
  return Reply::transition_to(back, r == StepResult::done ? "recovery turn done: retry the leg"
                                                          : "recovery turn failed: retry the leg");
}

Reply NavigateMission::return_home(const Event& e) {
  if (leg_boundary(e)) return Reply::handled();
  bool handled = false;
  const StepResult r = travel_event(e, Point2{0.0, 0.0}, 0.0, options_.home_tolerance_m,
                                    kNavigatePlannerHome, handled);
  if (!handled) return Reply::unhandled();
  if (r == StepResult::running) return Reply::handled();
  if (r == StepResult::done) return Reply::transition_to(kSettle, "at home: settle");
  if (consecutive_failures_ >= options_.max_consecutive_motion_failures) return Reply::unhandled();
  if (++leg_failures_ < options_.max_home_attempts)
    return Reply::transition_to(kRecover, "return home failed: recovery turn");
  fault_reason_ = "return home failed";
  return Reply::transition_to(kSafeStop, "return home failed");
}

Reply NavigateMission::done(const Event& e) {
  if (e.signal == kSignalEntry) {
    termination_ = "navigation complete: home reached";
    return Reply::handled();
  }
  return e.signal == kTick ? Reply::handled() : Reply::unhandled();
}

Reply NavigateMission::fault(const Event& e) {
  if (e.signal == kSignalEntry) {
    termination_ = fault_reason_[0] ? fault_reason_ : "fault";
    return Reply::handled();
  }
  return e.signal == kTick || e.signal == kFaultSignal ? Reply::handled() : Reply::unhandled();
}

Reply NavigateMission::safe_stop(const Event& e) {
  if (e.signal == kSignalEntry) {
    travel_.abandon(explorer_);
    if (motion_ != nullptr) motion_->cancel();
    stop_sent_ = false;
    return Reply::handled();
  }
  if (e.signal == kTick && !stop_sent_) {
    send_stop_once(kNavigatePlannerRecovery);
    return Reply::handled();
  }
  return Reply::unhandled();
}

}  // namespace sae::fsm
