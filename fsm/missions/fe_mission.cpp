#include "fsm/missions/fe_mission.hpp"

#include <cmath>

#include "hal/support/declared_ranges.hpp"

namespace sae::fsm {

namespace {
constexpr std::uint32_t kFrontierPlanner = 2;
constexpr std::uint32_t kHomePlanner = 3;
}  // namespace

const StateSpec FeMission::kStates[kStateCount] = {
    {"discovery", kTop, kLookAround, &member_handler<&FeMission::discovery>},
    {"look_around", kDiscovery, kNoInitial, &member_handler<&FeMission::look_around>},
    {"exploring", kDiscovery, kNoInitial, &member_handler<&FeMission::exploring>},
    {"return_home", kTop, kNoInitial, &member_handler<&FeMission::return_home>},
    {"done", kTop, kNoInitial, &member_handler<&FeMission::done>},
    {"failed", kTop, kNoInitial, &member_handler<&FeMission::failed>},
};

Status FeMissionOptions::validate() const {
  ValidationReport report("fe mission");
  check_declared_ranges(*this, report, "");
  return report.status();
}

void FeMissionOptions::declare_settings(SettingsScope scope) {
  scope.real("max_exploration_s", max_exploration_s, "s", {1.0, 1e6});
  scope.flag("initial_look_around", initial_look_around);
  scope.integer("look_arounds_before_giving_up", look_arounds_before_giving_up, "turns", {0, 100});
}

// One event a tick (a state entered this tick acts on the next), as FE has always stepped.
constexpr int kFeStepsPerTick = 1;
constexpr int kFeMaxConsecutiveInvalidInputs = 5;
constexpr std::size_t kFeTransitionLogCapacity = 256;

FeMission::FeMission() : MissionMachine(kStates, kStateCount, kDiscovery, HsmOptions{}) {}

Status FeMission::reserve(const ExplorationOptions& exploration, const FeMissionOptions& options,
                          const algos::OccupancyGrid& geometry) {
  Status s = exploration.validate();
  if (!s) return s;
  s = options.validate();
  if (!s) return s;
  exploration_ = exploration;
  options_ = options;
  s = explorer_.reserve(exploration.explorer, geometry);
  if (!s) return s;
  s = goal_loop_.configure(exploration.goal_loop);
  if (!s) return s;
  bytes_ =
      FrontierExplorer::bytes_required(exploration.explorer, geometry) +
      machine_bytes(HsmOptions{}, kFeTransitionLogCapacity, exploration.explorer.max_path_points);
  s = start_machine(Frame{kDone, kFailed, kFeStepsPerTick, kFeMaxConsecutiveInvalidInputs,
                          kFeTransitionLogCapacity, exploration.explorer.max_path_points},
                    geometry);
  if (!s) return s.with_context("fe mission");
  return Status::ok();
}

std::size_t FeMission::bytes_required() const { return bytes_; }

void FeMission::on_first_tick() { start_s_ = now_s(); }

bool FeMission::post_mission_events() {
  return exploring_armed_ && now_s() - start_s_ >= options_.max_exploration_s &&
         dispatch(Event::of(kExplorationTimeUp));
}

void FeMission::send_planned(std::uint32_t planner_id) {
  plan_.plan_id = next_plan_id_++;
  plan_.planner_id = planner_id;
  active_plan_id_ = plan_.plan_id;
  ++statistics_.plans_sent;
  motion_->send(plan_);
}

void FeMission::send_path(std::uint32_t planner_id, bool final_yaw, double yaw, double tolerance_m,
                          double yaw_tolerance) {
  set_follow_path(final_yaw, yaw, tolerance_m, yaw_tolerance);
  send_planned(planner_id);
}

Reply FeMission::discovery(const Event& e) {
  if (e.signal == kSignalExit) statistics_.exploration_time_s = now_s() - start_s_;
  if (e.signal == kFaultSignal) return Reply::transition_to(kFailed, fault_reason_);
  return Reply::unhandled();
}

Reply FeMission::look_around(const Event& e) {
  if (e.signal == kSignalEntry) {
    // A goal plan may still run until the turn preempts it: only the turn's end is this state's.
    active_plan_id_ = 0;
    sent_look_around_ = false;
    return Reply::handled();
  }
  if (e.signal == kPlanEnded) {
    // Only the turn is in flight here: whatever its end, the frontiers are looked at again.
    goal_loop_.enter(explorer_, now_s());
    return Reply::transition_to(kExploring, "looked around");
  }
  if (e.signal != kTick) return Reply::unhandled();
  if (!options_.initial_look_around && statistics_.look_arounds == 0 && look_arounds_ == 0)
    return Reply::transition_to(kExploring, "look-around disabled");
  if (!sent_look_around_) {
    plan_.kind = algos::PlanKind::rotate_full_turn;
    plan_.path.clear();
    plan_.final_yaw_rad.reset();
    plan_.rotation_rad = 2.0 * kPi;
    plan_.rotation_rate_rad_s = 0.0;
    plan_.yaw_tolerance_rad = 0.1;
    plan_.timeout_s = 0.0;
    send_planned(kFrontierPlanner);
    sent_look_around_ = true;
    ++statistics_.look_arounds;
  }
  return Reply::handled();
}

Reply FeMission::exploring(const Event& e) {
  if (e.signal == kSignalEntry || e.signal == kSignalExit) {
    exploring_armed_ = e.signal == kSignalEntry;
    return Reply::handled();
  }
  if (e.signal == kExplorationTimeUp) {
    exploration_end_ = "exploration time limit";
    return Reply::transition_to(kReturnHome, exploration_end_);
  }
  if (e.signal == kPlanEnded) {
    goal_loop_.plan_ended(plan_outcome(e), explorer_, snapshot().grid, now_s());
    return Reply::handled();
  }
  if (e.signal != kTick) return Reply::unhandled();
  const double now_s = this->now_s();
  const bool may_plan = input_->snapshot != nullptr && input_->snapshot->sequence != 0;
  switch (goal_loop_.tick(explorer_, input_->snapshot->grid, input_->pose, now_s, may_plan,
                          work_units_)) {
    case GoalLoopAction::none:
      return Reply::handled();
    case GoalLoopAction::goal_kept:
      look_arounds_ = 0;
      return Reply::handled();
    case GoalLoopAction::send_goal:
      look_arounds_ = 0;
      send_path(kFrontierPlanner, true, explorer_.goal().pose.yaw,
                exploration_.goal_position_tolerance_m, 0.3);
      goal_loop_.goal_sent(explorer_);
      return Reply::handled();
    case GoalLoopAction::exploration_complete:
      exploration_end_ = "exploration complete: no reachable frontier";
      return Reply::transition_to(kReturnHome, exploration_end_);
    case GoalLoopAction::frontiers_unreachable:
      if (look_arounds_ < options_.look_arounds_before_giving_up) {
        ++look_arounds_;
        goal_loop_.reset_unreachable();
        return Reply::transition_to(kLookAround, "no usable frontier: look around");
      }
      exploration_end_ = "exploration complete: remaining frontiers unreachable";
      return Reply::transition_to(kReturnHome, exploration_end_);
  }
  return Reply::handled();
}

Reply FeMission::return_home(const Event& e) {
  if (e.signal == kSignalEntry) {
    // A goal plan may still run until the plan home preempts it (discovery's time limit ends it
    // under way): its end is not the way home's.
    active_plan_id_ = 0;
    home_plan_needed_ = true;
    home_planning_ = false;
    goal_loop_.enter(explorer_, now_s());
    return Reply::handled();
  }
  if (e.signal == kFaultSignal) return Reply::transition_to(kFailed, fault_reason_);
  if (e.signal == kPlanEnded) {
    if (plan_outcome(e) == algos::MotionOutcome::reached)
      return Reply::transition_to(kDone, "returned home");
    home_plan_needed_ = true;
    return Reply::handled();
  }
  if (e.signal != kTick) return Reply::unhandled();
  if (!home_plan_needed_) return Reply::handled();
  algos::SearchStatus s = algos::SearchStatus::idle;
  if (!home_planning_) {
    // Plan on a fresh snapshot only: the same map gives the same answer.
    if (input_->snapshot == nullptr || input_->snapshot->sequence == 0 ||
        input_->snapshot->sequence == home_snapshot_)
      return Reply::handled();
    home_snapshot_ = input_->snapshot->sequence;
    if (++statistics_.home_attempts > static_cast<std::uint64_t>(exploration_.max_home_attempts)) {
      termination_ = last_home_failure_;
      return Reply::transition_to(kFailed, termination_);
    }
    // The plan spans ticks: its costmap update and search advance a slice per tick.
    home_planning_ = true;
    if (!explorer_.begin_plan(input_->snapshot->grid, input_->pose, Point2{0.0, 0.0},
                              exploration_.goal_loop.search_expansions_per_tick, work_units_, s))
      return Reply::handled();
  } else if (!explorer_.continue_plan(exploration_.goal_loop.search_expansions_per_tick,
                                      work_units_, s)) {
    return Reply::handled();
  }
  home_planning_ = false;
  if (s != algos::SearchStatus::found) {
    last_home_failure_ = s == algos::SearchStatus::invalid_endpoint
                             ? "return home failed: home or robot cell not traversable"
                         : s == algos::SearchStatus::capacity_reached
                             ? "return home failed: search capacity reached"
                             : "return home failed: no path home";
    return Reply::handled();
  }
  last_home_failure_ = "return home failed: the motion planner could not follow the path home";
  home_plan_needed_ = false;
  explorer_.start_path_at(input_->pose.position());  // the plan took ticks
  send_path(kHomePlanner, true, 0.0, exploration_.home_position_tolerance_m,
            exploration_.home_yaw_tolerance_rad);
  return Reply::handled();
}

Reply FeMission::done(const Event& e) {
  if (e.signal == kSignalEntry) {
    termination_ = "returned home";
    if (input_) statistics_.finished_time_s = now_s() - start_s_;
    return Reply::handled();
  }
  return e.signal == kTick ? Reply::handled() : Reply::unhandled();
}

Reply FeMission::failed(const Event& e) {
  if (e.signal == kSignalEntry) {
    if (termination_[0] == '\0') termination_ = fault_reason_;
    if (input_) statistics_.finished_time_s = now_s() - start_s_;
    return Reply::handled();
  }
  return e.signal == kTick || e.signal == kFaultSignal ? Reply::handled() : Reply::unhandled();
}

}  // namespace sae::fsm
