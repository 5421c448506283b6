// The SAE mission machine: its state table and every state's handler (Discovery{LH-ALC, FE},
// ReturnHome, Refinement{GGS}, FinalReturn, Done, SafeStop) with the travel and rotation steps
// they share. Over 600 lines on purpose: the handlers are members of the one SaeMission and work
// on its private state (plan ids, travel, lighthouse markers); the planners they drive are in
// their own files (lh_alc_planner, ggs_planner, travel_planner, frontier_goal_loop).
#include "fsm/missions/sae_mission.hpp"

#include <cmath>

namespace sae::fsm {

namespace {
using algos::MotionOutcome;

HsmOptions machine_options() { return mission_machine_options(4); }
}  // namespace

namespace {
using S = SaeMission;
}  // namespace

const StateSpec SaeMission::kStates[kStateCount] = {
    {"active", kTop, kDiscovery, &member_handler<&S::active>, true},
    {"discovery", kActive, kLhAlc, &member_handler<&S::discovery>},
    {"lh_alc", kDiscovery, kHomeLighthouse, nullptr},
    {"home_lighthouse", kLhAlc, kNoInitial, &member_handler<&S::home_lighthouse>},
    {"new_lighthouse", kLhAlc, kNoInitial, &member_handler<&S::new_lighthouse>},
    {"connect_travel", kLhAlc, kNoInitial, &member_handler<&S::connect_travel>},
    {"connect_rotate", kLhAlc, kNoInitial, &member_handler<&S::connect_rotate>},
    {"revisit_travel", kLhAlc, kNoInitial, &member_handler<&S::revisit_travel>},
    {"revisit_rotate", kLhAlc, kNoInitial, &member_handler<&S::revisit_rotate>},
    {"fe", kDiscovery, kExploring, nullptr},
    {"exploring", kFe, kNoInitial, &member_handler<&S::exploring>},
    {"return_home", kActive, kReturnHomeTravel, nullptr},
    {"return_home_travel", kReturnHome, kNoInitial, &member_handler<&S::return_home_travel>},
    {"return_home_rotate", kReturnHome, kNoInitial, &member_handler<&S::return_home_rotate>},
    {"refinement", kActive, kGgsClockwise, &member_handler<&S::refinement>},
    {"ggs_clockwise", kRefinement, kNoInitial, &member_handler<&S::ggs_tour>},
    {"ggs_anticlockwise", kRefinement, kNoInitial, &member_handler<&S::ggs_tour>},
    {"final_return", kActive, kFinalReturnTravel, nullptr},
    {"final_return_travel", kFinalReturn, kNoInitial, &member_handler<&S::final_return_travel>},
    {"final_return_rotate", kFinalReturn, kNoInitial, &member_handler<&S::final_return_rotate>},
    {"done", kTop, kNoInitial, &member_handler<&S::done>},
    {"paused", kTop, kNoInitial, &member_handler<&S::paused>},
    {"fault", kTop, kSafeStop, &member_handler<&S::fault>},
    {"safe_stop", kFault, kNoInitial, &member_handler<&S::safe_stop>},
};

namespace {

// The planners' options from SAE's, in one place for the reservation and its size.
GgsOptions ggs_options(const SaeOptions& o) {
  GgsOptions go;
  go.vertex_skip_distance_m = o.ggs_vertex_skip_distance_m;
  go.snap_radius_m = o.ggs_snap_radius_m;
  go.max_points = o.max_keyframes;
  go.max_vertices = o.ggs_max_vertices;
  return go;
}

LighthouseOptions lighthouse_options(const SaeOptions& o) {
  LighthouseOptions lo;
  lo.max_lighthouses = o.max_lighthouses;
  lo.max_keyframes_per_lighthouse = o.max_keyframes_per_lighthouse;
  lo.max_connections = 2 * o.max_lighthouses;
  return lo;
}

}  // namespace

SaeMission::SaeMission() : MissionMachine(kStates, kStateCount, kActive, machine_options()) {}

std::size_t SaeMission::bytes_required(const ExplorationOptions& x, const SaeOptions& o,
                                       const algos::OccupancyGrid& g) {
  return FrontierExplorer::bytes_required(x.explorer, g) +
         GgsPlanner::bytes_required(ggs_options(o), g.cell_count()) +
         LighthouseRegistry::bytes_required(lighthouse_options(o)) +
         machine_bytes(machine_options(), o.transition_log_capacity, x.explorer.max_path_points);
}

Status SaeMission::reserve(const ExplorationOptions& exploration, const SaeOptions& options,
                           const algos::OccupancyGrid& geometry) {
  Status s = exploration.validate();
  if (!s) return s.with_context("sae");
  s = options.validate();
  if (!s) return s;
  if (geometry.cell_count() == 0)
    return Status::error("sae mission: the snapshot geometry grid is empty");
  if (machine_reserved()) return Status::error("sae mission: reserve() called twice");
  exploration_ = exploration;
  options_ = options;
  s = explorer_.reserve(exploration.explorer, geometry);
  if (!s) return s.with_context("sae mission");
  s = goal_loop_.configure(exploration.goal_loop);
  if (!s) return s.with_context("sae mission");
  s = ggs_.reserve(ggs_options(options), geometry.cell_count());
  if (!s) return s.with_context("sae mission");
  s = lighthouses_.reserve(lighthouse_options(options));
  if (!s) return s.with_context("sae mission");
  alc_.configure(options.alc);
  bytes_ = bytes_required(exploration, options, geometry);
  s = start_machine(
      Frame{kDone, kFault, options.max_steps_per_tick, options.max_consecutive_invalid_inputs,
            options.transition_log_capacity, exploration.explorer.max_path_points},
      geometry);
  if (!s) return s.with_context("sae mission");
  return Status::ok();
}

const char* SaeMission::signal_name(Signal signal) const {
  return own_signal_name(signal,
                         {"pause", "resume", "snapshot_new", "discovery_time_up", "alc_triggered"});
}

void SaeMission::on_first_tick() {
  start_s_ = now_s();
  alc_.start(start_s_);
}

void SaeMission::before_steps() {
  const WorldSnapshot& snap = snapshot();
  if (snap.sequence != 0 && !statistics_.discovery.started) start_phase(statistics_.discovery);
  if (snap.sequence != 0 && snap.sequence != last_sequence_) {
    last_sequence_ = snap.sequence;
    statistics_.work_units += lighthouses_.refresh(snap.keyframes);
    dispatch(Event::of(kSnapshotNew));
  }
  alc_.update_watch(snap.loop_closures, now_s(), lighthouses_);
  if (pending_pause_) {
    pending_pause_ = false;
    dispatch(Event::of(kPause));
  }
  if (pending_resume_) {
    pending_resume_ = false;
    dispatch(Event::of(kResume));
  }
  if (machine_.is_in(kPaused)) ++statistics_.paused_ticks;
}

bool SaeMission::post_mission_events() {
  if (!exploring_armed_) return false;
  if (now_s() - start_s_ >= options_.max_discovery_s && dispatch(Event::of(kDiscoveryTimeUp)))
    return true;
  if (snapshot().sequence == 0) return false;
  const AlcDecision d =
      alc_.evaluate(snapshot(), now_s(), lighthouses_, reference_valid_, reference_id_);
  return d.trigger != AlcTrigger::none && dispatch(Event::with(kAlcTriggered, d));
}

void SaeMission::after_steps() {
  if (statistics_.discovery.started && !statistics_.discovery.ended)
    update_phase(statistics_.discovery, false);
  if (statistics_.refinement.started && !statistics_.refinement.ended)
    update_phase(statistics_.refinement, false);
}

void SaeMission::start_phase(SaePhaseStatistics& p) {
  const WorldSnapshot& snap = *input_->snapshot;
  p.started = true;
  p.start_keyframes = snap.keyframes.size();
  p.start_loop_closures = snap.loop_closures;
  p.start_s = now_s();
}

void SaeMission::update_phase(SaePhaseStatistics& p, bool end) {
  if (input_ == nullptr || input_->snapshot == nullptr) return;
  const WorldSnapshot& snap = *input_->snapshot;
  p.keyframes =
      snap.keyframes.size() > p.start_keyframes ? snap.keyframes.size() - p.start_keyframes : 0;
  p.loop_closures =
      snap.loop_closures > p.start_loop_closures ? snap.loop_closures - p.start_loop_closures : 0;
  p.time_s = now_s() - p.start_s;
  if (end) p.ended = true;
}

void SaeMission::update_reference() {
  const NearestLighthouse n = lighthouses_.nearest(input_->pose.position());
  std::uint32_t id = 0;
  if (!n.found || !lighthouses_.reference_keyframe(n.index, id)) return;
  if (reference_valid_ && id == reference_id_) return;
  reference_valid_ = true;
  reference_id_ = id;
  motion_->set_uncertainty_reference(id);
}

// --- steps -------------------------------------------------------------------------------------

void SaeMission::begin_step() {
  travel_.abandon(explorer_);
  reset_plan_step();
  step_failures_ = 0;
  rotation_done_ = false;
}

bool SaeMission::on_entry(const Event& e) {
  if (e.signal != kSignalEntry) return false;
  if (machine_.entering_by_history()) {
    // Back from Paused: the plan was cancelled; the step keeps its progress and re-plans.
    active_plan_id_ = 0;
    need_plan_ = true;
  } else {
    begin_step();
  }
  return true;
}

TravelSlice SaeMission::travel_slice() const {
  TravelSlice slice;
  slice.max_expansions = exploration_.goal_loop.search_expansions_per_tick;
  slice.max_cells = exploration_.explorer.costmap_cells_per_step;
  return slice;
}

TravelPlanner::Progress SaeMission::plan_travel_slice(Point2 target) {
  const TravelPlanner::Progress progress = step_travel_plan(
      target, options_.ggs_snap_radius_m, ggs_.reachable(), travel_slice(), statistics_.work_units);
  if (progress == TravelPlanner::Progress::found) {
    explorer_.start_path_at(input_->pose.position());
    if (explorer_.path().empty()) return TravelPlanner::Progress::failed;
  }
  return progress;
}

SaeMission::StepResult SaeMission::on_plan_failure(int max_attempts) {
  need_plan_ = true;
  if (++step_failures_ >= max_attempts) {
    ++statistics_.steps_abandoned;
    return StepResult::abandoned;
  }
  return StepResult::running;
}

SaeMission::StepResult SaeMission::rotation_plan_ended(MotionOutcome outcome) {
  if (outcome == MotionOutcome::reached) {
    consecutive_failures_ = 0;
    rotation_sign_ = -rotation_sign_;
    return StepResult::done;
  }
  if (is_motion_failure(outcome)) {
    ++statistics_.motion_failures;
    ++consecutive_failures_;
    const StepResult r = on_plan_failure(options_.max_step_attempts);
    if (r != StepResult::running) {
      rotation_sign_ = -rotation_sign_;
      return r;
    }
  }
  need_plan_ = true;  // a retry, or preempted/cancelled by someone else (not a failure)
  return StepResult::running;
}

SaeMission::StepEvent SaeMission::rotation_event(const Event& e, double rotation_rad,
                                                 StepResult& result) {
  if (e.signal == kPlanEnded) {
    result = rotation_plan_ended(plan_outcome(e));
    return result == StepResult::running ? StepEvent::retrying : StepEvent::result;
  }
  if (e.signal != kTick) return StepEvent::other;
  if (need_plan_)
    send_rotation(rotation_rad, options_.rotation_rate_rad_s, options_.rotation_yaw_tolerance_rad,
                  kSaePlannerLighthouse);
  result = StepResult::running;
  return StepEvent::result;
}

bool SaeMission::step_answers(StepEvent step_event, Reply& answer) {
  if (step_event == StepEvent::result) return false;
  answer = step_event == StepEvent::other ? Reply::unhandled() : Reply::handled();
  return true;
}

SaeMission::StepResult SaeMission::travel_plan_ended(MotionOutcome outcome, int max_attempts) {
  if (outcome == MotionOutcome::reached) {
    consecutive_failures_ = 0;
    return StepResult::done;
  }
  if (is_motion_failure(outcome)) {
    ++statistics_.motion_failures;
    ++consecutive_failures_;
    return on_plan_failure(max_attempts);
  }
  need_plan_ = true;
  return StepResult::running;
}

SaeMission::StepResult SaeMission::travel_tick(Point2 target, bool final_yaw, double yaw_rad,
                                               double tolerance_m, std::uint32_t planner_id,
                                               int max_attempts) {
  const TravelPlanner::Progress progress = plan_travel_slice(target);
  if (progress == TravelPlanner::Progress::running) return StepResult::running;
  if (progress == TravelPlanner::Progress::failed) {
    travel_plan_failed();
    if (active_plan_id_ == 0) motion_->cancel();
    return on_plan_failure(max_attempts);
  }
  set_path_plan(final_yaw, yaw_rad, tolerance_m, exploration_.home_yaw_tolerance_rad, planner_id);
  if (send_plan()) {
    need_plan_ = false;
  } else {
    travel_plan_failed();
    return on_plan_failure(max_attempts);
  }
  return StepResult::running;
}

SaeMission::StepEvent SaeMission::travel_event(const Event& e, Point2 target, bool final_yaw,
                                               double yaw_rad, double tolerance_m,
                                               std::uint32_t planner_id, int max_attempts,
                                               StepResult& result) {
  if (e.signal == kPlanEnded) {
    result = travel_plan_ended(plan_outcome(e), max_attempts);
    return result == StepResult::running ? StepEvent::retrying : StepEvent::result;
  }
  if (e.signal != kTick) return StepEvent::other;
  result = travel_tick(target, final_yaw, yaw_rad, tolerance_m, planner_id, max_attempts);
  return StepEvent::result;
}

void SaeMission::rotation_finished() {
  rotation_done_ = true;
  rotation_end_ns_ = input_->now_ns;
}

bool SaeMission::rotation_snapshot_ready() const {
  // The last rotation keyframes reach the snapshot only with the next snapshot after the end.
  return snapshot().stamp_ns >= rotation_end_ns_ ||
         hal::to_seconds(input_->now_ns - rotation_end_ns_) >= options_.snapshot_wait_s;
}

std::int64_t SaeMission::newest_keyframe_id() const {
  std::int64_t newest = -1;
  if (!have_snapshot()) return newest;
  for (const SnapshotKeyframe& k : snapshot().keyframes)
    if (static_cast<std::int64_t>(k.id) > newest) newest = k.id;
  return newest;
}

Point2 SaeMission::home_position() const {
  return lighthouses_.empty() ? Point2{0.0, 0.0} : lighthouses_[0].position;
}

// --- common handlers ---------------------------------------------------------------------------

Reply SaeMission::to_fault(const char* reason) {
  fault_reason_ = reason;
  return Reply::transition_to(kFault, reason);
}

// Pause and fault, for every state of the mission proper.
Reply SaeMission::active(const Event& e) {
  if (e.signal == kPause) return Reply::transition_to(kPaused, "pause command");
  if (e.signal == kFaultSignal) return Reply::transition_to(kFault, fault_reason_);
  return Reply::unhandled();
}

// --- Discovery ---------------------------------------------------------------------------------

Reply SaeMission::discovery(const Event& e) {
  if (e.signal == kSnapshotNew) {
    // The uncertainty reference follows the nearest lighthouse as the robot moves.
    update_reference();
    return Reply::handled();
  }
  return Reply::unhandled();
}

Reply SaeMission::home_lighthouse(const Event& e) {
  if (on_entry(e)) return Reply::handled();
  if (e.signal != kTick && e.signal != kPlanEnded) return Reply::unhandled();
  if (snapshot().sequence == 0) return Reply::handled();
  if (!rotation_done_) {
    StepResult r = StepResult::running;
    Reply answer;
    if (step_answers(rotation_event(e, options_.home_rotation_rad(), r), answer)) return answer;
    if (stuck()) return to_fault("repeated motion failures");
    if (r == StepResult::running) return Reply::handled();
    rotation_finished();
    if (r == StepResult::abandoned) {
      // Home must exist for the returns: made of whatever keyframes exist.
      if (lighthouses_.add(snapshot().keyframes, -1, input_->pose.position(), now_s()) ==
          LighthouseAddResult::added_fallback)
        ++statistics_.lighthouses_without_keyframes;
      return Reply::transition_to(
          kExploring, "home rotation failed: home lighthouse from the keyframes so far");
    }
  }
  if (!rotation_snapshot_ready()) return Reply::handled();
  if (lighthouses_.add(snapshot().keyframes, -1, input_->pose.position(), now_s()) ==
      LighthouseAddResult::added_fallback)
    ++statistics_.lighthouses_without_keyframes;
  update_reference();
  return Reply::transition_to(kExploring, "home lighthouse created: LH-ALC yields to FE");
}

Reply SaeMission::new_lighthouse(const Event& e) {
  if (on_entry(e)) {
    if (!machine_.entering_by_history()) keyframe_marker_ = newest_keyframe_id();
    return Reply::handled();
  }
  if (e.signal != kTick && e.signal != kPlanEnded) return Reply::unhandled();
  if (!rotation_done_) {
    StepResult r = StepResult::running;
    Reply answer;
    if (step_answers(rotation_event(e, options_.lighthouse_rotation_rad(), r), answer))
      return answer;
    if (stuck()) return to_fault("repeated motion failures");
    if (r == StepResult::running) return Reply::handled();
    if (r == StepResult::abandoned)
      return Reply::transition_to(kExploring, "lighthouse rotation failed: FE resumes");
    rotation_finished();
  }
  if (!rotation_snapshot_ready()) return Reply::handled();
  std::size_t index = 0;
  const LighthouseAddResult added = lighthouses_.add(snapshot().keyframes, keyframe_marker_,
                                                     input_->pose.position(), now_s(), &index);
  if (added == LighthouseAddResult::capacity_reached)
    return Reply::transition_to(kExploring, "lighthouse registry full: FE resumes");
  if (added == LighthouseAddResult::added_fallback) ++statistics_.lighthouses_without_keyframes;
  const NearestLighthouse n = lighthouses_.nearest(lighthouses_[index].position, index);
  if (!n.found) return Reply::transition_to(kExploring, "lighthouse created: FE resumes");
  connect_from_ = index;
  connect_to_ = n.index;
  return Reply::transition_to(kConnectTravel,
                              "lighthouse created: connect to the nearest earlier lighthouse");
}

// Connect and revisit drive to a lighthouse and turn there the same way; they differ only in
// which lighthouse, the ALC watch's kind and what a finished turn does.
Reply SaeMission::lighthouse_travel(const Event& e, std::size_t lighthouse,
                                    const char* failed_reason, StateId rotate_state,
                                    const char* arrived_reason) {
  if (on_entry(e)) return Reply::handled();
  StepResult r = StepResult::running;
  Reply answer;
  if (step_answers(travel_event(e, lighthouses_[lighthouse].position, false, 0.0,
                                options_.lighthouse_position_tolerance_m, kSaePlannerLighthouse,
                                options_.max_step_attempts, r),
                   answer))
    return answer;
  if (stuck()) return to_fault("repeated motion failures");
  if (r == StepResult::abandoned) return Reply::transition_to(kExploring, failed_reason);
  if (r == StepResult::done) return Reply::transition_to(rotate_state, arrived_reason);
  return Reply::handled();
}

// A full turn at a lighthouse with its loop-closure watch: the connect and revisit turns, and
// the turns at home after the returns (home is lighthouse 0).
Reply SaeMission::lighthouse_rotate(const Event& e, VisitKind kind, std::size_t lighthouse,
                                    StateId next_state, const char* done_reason,
                                    const char* failed_reason, bool connect_when_done) {
  if (on_entry(e)) {
    if (!machine_.entering_by_history() && have_snapshot())
      alc_.begin_watch(kind, lighthouse, snapshot().loop_closures, lighthouses_);
    return Reply::handled();
  }
  StepResult r = StepResult::running;
  Reply answer;
  if (step_answers(rotation_event(e, options_.lighthouse_rotation_rad(), r), answer)) return answer;
  if (stuck()) return to_fault("repeated motion failures");
  if (r == StepResult::running) return Reply::handled();
  alc_.end_watch_rotation(now_s());
  if (r == StepResult::done && connect_when_done)
    lighthouses_.connect(connect_from_, connect_to_, now_s());
  return Reply::transition_to(next_state, r == StepResult::done ? done_reason : failed_reason);
}

Reply SaeMission::connect_travel(const Event& e) {
  return lighthouse_travel(e, connect_to_, "connect travel failed: FE resumes", kConnectRotate,
                           "at the earlier lighthouse: rotate to connect");
}

Reply SaeMission::connect_rotate(const Event& e) {
  return lighthouse_rotate(e, VisitKind::connect, connect_to_, kExploring,
                           "lighthouses connected: FE resumes",
                           "connect rotation failed: FE resumes", true);
}

Reply SaeMission::revisit_travel(const Event& e) {
  return lighthouse_travel(e, revisit_target_, "revisit travel failed: FE resumes", kRevisitRotate,
                           "at the lighthouse: rotate for a loop closure");
}

Reply SaeMission::revisit_rotate(const Event& e) {
  return lighthouse_rotate(e, revisit_kind_, revisit_target_, kExploring,
                           "revisit done: FE resumes", "revisit rotation failed: FE resumes",
                           false);
}

Reply SaeMission::exploring(const Event& e) {
  switch (e.signal) {
    case kSignalEntry:
      active_plan_id_ = 0;
      exploring_armed_ = true;
      // The goal plan was preempted (or cancelled by the pause): the loop starts afresh.
      goal_loop_.enter(explorer_, now_s());
      if (have_snapshot()) alc_.mark_seen(snapshot());
      return Reply::handled();
    case kSignalExit:
      exploring_armed_ = false;
      // The travel steps plan on the same costmap and search: a sliced evaluation cannot go on.
      explorer_.abandon_evaluation();
      return Reply::handled();
    case kDiscoveryTimeUp:
      return Reply::transition_to(kReturnHome, "discovery time limit");
    case kAlcTriggered:
      return alc_triggered(e.payload_as<AlcDecision>());
    case kPlanEnded:
      return explore_plan_ended(plan_outcome(e));
    case kTick:
      return explore_tick();
    default:
      return Reply::unhandled();
  }
}

Reply SaeMission::alc_triggered(const AlcDecision& d) {
  if (d.trigger == AlcTrigger::view_score)
    return Reply::transition_to(
        kNewLighthouse, "view score above threshold, no lighthouse within spacing: create one");
  const NearestLighthouse n = lighthouses_.nearest(input_->pose.position());
  if (!n.found) return Reply::handled();
  alc_.accept(d.trigger, now_s());
  revisit_target_ = n.index;
  revisit_kind_ =
      d.trigger == AlcTrigger::timer ? VisitKind::alc_timer : VisitKind::alc_uncertainty;
  return Reply::transition_to(
      kRevisitTravel, d.trigger == AlcTrigger::timer
                          ? "ALC timer: revisit the closest lighthouse"
                          : "relative uncertainty above threshold: revisit the closest lighthouse");
}

Reply SaeMission::explore_plan_ended(MotionOutcome outcome) {
  if (outcome == MotionOutcome::reached) consecutive_failures_ = 0;
  if (goal_loop_.plan_ended(outcome, explorer_, snapshot().grid, now_s())) {
    ++statistics_.motion_failures;
    if (++consecutive_failures_ >= options_.max_consecutive_motion_failures)
      return to_fault("repeated motion failures");
  }
  return Reply::handled();
}

Reply SaeMission::explore_tick() {
  const double now = now_s();
  const WorldSnapshot& snap = snapshot();
  const bool may_plan = snap.sequence != 0 && plans_this_tick_ == 0;
  switch (
      goal_loop_.tick(explorer_, snap.grid, input_->pose, now, may_plan, statistics_.work_units)) {
    case GoalLoopAction::none:
    case GoalLoopAction::goal_kept:
      return Reply::handled();
    case GoalLoopAction::send_goal:
      set_path_plan(true, explorer_.goal().pose.yaw, exploration_.goal_position_tolerance_m,
                    options_.goal_yaw_tolerance_rad, kSaePlannerFrontier);
      if (!send_plan()) {
        ++statistics_.planning_failures;
        goal_loop_.goal_refused(explorer_, snap.grid, now);
        return Reply::handled();
      }
      goal_loop_.goal_sent(explorer_);
      return Reply::handled();
    case GoalLoopAction::exploration_complete:
      return Reply::transition_to(kReturnHome, "exploration complete: no reachable frontier");
    case GoalLoopAction::frontiers_unreachable:
      return Reply::transition_to(kReturnHome,
                                  "exploration complete: remaining frontiers unreachable");
  }
  return Reply::handled();
}

// --- ReturnHome --------------------------------------------------------------------------------

// Travel home and rotate there: shared by ReturnHome and FinalReturn, which differ only in the
// final yaw, the visit kind recorded for the loop-closure watch and where they go next.
Reply SaeMission::home_travel(const Event& e, bool final_yaw, const char* failure,
                              StateId rotate_state, const char* reached_reason,
                              bool refine_on_failure) {
  if (on_entry(e)) return Reply::handled();
  StepResult r = StepResult::running;
  Reply answer;
  if (step_answers(
          travel_event(e, home_position(), final_yaw, 0.0, exploration_.home_position_tolerance_m,
                       kSaePlannerHome, exploration_.max_home_attempts, r),
          answer))
    return answer;
  const bool is_stuck = stuck();
  if (is_stuck || r == StepResult::abandoned) {
    // The return home between the phases only closes the loop at the home lighthouse; GGS's tour
    // starts from wherever the robot is, leaves it elsewhere, and the final return then tries
    // again from there (aws_bookstore seed 3 stopped 13.7 m from home with its map complete).
    if (refine_on_failure) {
      consecutive_failures_ = 0;
      ++statistics_.home_returns_abandoned;
      return Reply::transition_to(kRefinement, is_stuck
                                                   ? "return home abandoned after repeated "
                                                     "motion failures: refinement starts"
                                                   : "return home abandoned: refinement starts");
    }
    return to_fault(is_stuck ? "repeated motion failures" : failure);
  }
  if (r == StepResult::done) return Reply::transition_to(rotate_state, reached_reason);
  return Reply::handled();
}

Reply SaeMission::return_home_travel(const Event& e) {
  return home_travel(e, false, "return home failed", kReturnHomeRotate,
                     "home reached: rotate at the home lighthouse", true);
}

Reply SaeMission::return_home_rotate(const Event& e) {
  return lighthouse_rotate(e, VisitKind::home_return, 0, kRefinement,
                           "at the home lighthouse: refinement starts",
                           "home rotation failed: refinement starts", false);
}

// --- Refinement --------------------------------------------------------------------------------

Reply SaeMission::refinement(const Event& e) {
  if (e.signal == kSignalEntry && !machine_.entering_by_history()) {
    route_planned_ = false;
    route_stage_ = RouteStage::costmap;
    route_started_ = false;
    leg_ = 0;
    if (have_snapshot()) {
      update_phase(statistics_.discovery, true);
      start_phase(statistics_.refinement);
      statistics_.exploration_time_without_ggs_s = now_s() - start_s_;
    }
    return Reply::handled();
  }
  return Reply::unhandled();
}

Reply SaeMission::ggs_plan_route() {
  const WorldSnapshot& snap = snapshot();
  if (snap.sequence == 0 || !take_planning_slice()) return Reply::handled();
  if (route_stage_ == RouteStage::costmap) {
    // The explorer's costmap brought up to this snapshot (a trivial plan to the robot itself).
    algos::SearchStatus status = algos::SearchStatus::idle;
    const bool done =
        route_started_ ? explorer_.continue_plan(exploration_.goal_loop.search_expansions_per_tick,
                                                 statistics_.work_units, status)
                       : explorer_.begin_plan(snap.grid, input_->pose, input_->pose.position(),
                                              exploration_.goal_loop.search_expansions_per_tick,
                                              statistics_.work_units, status);
    route_started_ = true;
    if (!done) return Reply::handled();
    if (!explorer_.costmap().built()) return Reply::transition_to(kFinalReturn, "GGS: no route");
    route_stage_ = RouteStage::ggs;
    route_started_ = false;
    return Reply::handled();
  }
  // The hull over this snapshot's keyframes, then the flood and the vertex goals in slices.
  const GgsOutcome outcome =
      route_started_
          ? ggs_.step(exploration_.explorer.costmap_cells_per_step, statistics_.work_units)
          : ggs_.begin(explorer_.costmap(), snap.keyframes, input_->pose.position(),
                       statistics_.work_units);
  route_started_ = true;
  if (outcome == GgsOutcome::running) return Reply::handled();
  route_planned_ = true;
  route_stage_ = RouteStage::planned;
  if (outcome != GgsOutcome::planned) return Reply::transition_to(kFinalReturn, "GGS: no route");
  return Reply::unhandled();  // planned: the tour starts in this event
}

Reply SaeMission::ggs_tour_done(bool clockwise) {
  if (clockwise)
    return Reply::transition_to(kGgsAnticlockwise, "GGS clockwise tour done: anticlockwise");
  return Reply::transition_to(kFinalReturn, "GGS tour done: final return home");
}

// A leg that ended: counted, and the next one begun (its plan on the next kTick); none left ends
// the tour. Repeated motion failures give GGS up: it is a refinement, and the final return is
// still tried (it faults if it fails too) rather than stopping away from home.
Reply SaeMission::ggs_leg_finished(StepResult r, bool clockwise) {
  if (stuck()) {
    consecutive_failures_ = 0;
    return Reply::transition_to(kFinalReturn, "GGS abandoned after repeated motion failures");
  }
  if (r == StepResult::running) return Reply::handled();
  if (r == StepResult::done)
    ++statistics_.ggs_legs;
  else
    ++statistics_.ggs_legs_skipped;
  ++leg_;
  begin_step();
  const std::size_t end = clockwise ? ggs_.clockwise_points() : ggs_.route().size();
  return leg_ >= end ? ggs_tour_done(clockwise) : Reply::unhandled();
}

Reply SaeMission::ggs_tour(const Event& e) {
  if (on_entry(e)) return Reply::handled();
  if (e.signal != kTick && e.signal != kPlanEnded) return Reply::unhandled();
  const bool clockwise = machine_.current_state() == kGgsClockwise;
  if (e.signal == kPlanEnded) {
    // Only a leg sends plans, so the route is planned.
    const StepResult r = travel_plan_ended(plan_outcome(e), options_.max_step_attempts);
    if (r == StepResult::running) return Reply::handled();  // retried on the next kTick
    const Reply after = ggs_leg_finished(r, clockwise);
    return after.kind == Reply::Kind::unhandled ? Reply::handled() : after;
  }
  if (!route_planned_) {
    const Reply planning = ggs_plan_route();
    if (planning.kind != Reply::Kind::unhandled) return planning;
  }
  const std::size_t end = clockwise ? ggs_.clockwise_points() : ggs_.route().size();
  if (leg_ >= end) return ggs_tour_done(clockwise);
  // A leg that gives up (planning failures) lets the next one start in the same tick.
  while (leg_ < end) {
    const StepResult r =
        travel_tick(ggs_.route()[leg_], false, 0.0, options_.ggs_position_tolerance_m,
                    kSaePlannerGgs, options_.max_step_attempts);
    const Reply after = ggs_leg_finished(r, clockwise);
    if (after.kind != Reply::Kind::unhandled) return after;
  }
  return ggs_tour_done(clockwise);
}

// --- FinalReturn, Done, Paused, Fault ----------------------------------------------------------

Reply SaeMission::final_return_travel(const Event& e) {
  return home_travel(e, true, "final return home failed", kFinalReturnRotate,
                     "home reached: final rotation", false);
}

Reply SaeMission::final_return_rotate(const Event& e) {
  return lighthouse_rotate(e, VisitKind::final_return, 0, kDone, "final global correction at home",
                           "final rotation failed: done at home", false);
}

Reply SaeMission::done(const Event& e) {
  if (e.signal == kSignalEntry) {
    termination_ = "mission complete";
    if (have_snapshot()) {
      alc_.flush_watch(snapshot().loop_closures, lighthouses_);
      update_phase(statistics_.refinement, true);
      statistics_.exploration_time_with_ggs_s = now_s() - start_s_;
    }
    return Reply::handled();
  }
  return e.signal == kTick ? Reply::handled() : Reply::unhandled();
}

Reply SaeMission::paused(const Event& e) {
  if (e.signal == kSignalEntry) {
    if (motion_ != nullptr) motion_->cancel();
    active_plan_id_ = 0;
    return Reply::handled();
  }
  if (e.signal == kResume) return Reply::transition_to_history(kActive, "resume command");
  if (e.signal == kFaultSignal) return Reply::transition_to(kFault, fault_reason_);
  return e.signal == kTick || e.signal == kPause ? Reply::handled() : Reply::unhandled();
}

Reply SaeMission::fault(const Event& e) {
  if (e.signal == kSignalEntry) {
    termination_ = fault_reason_;
    if (motion_ != nullptr) motion_->cancel();
    active_plan_id_ = 0;
    stop_sent_ = false;
    if (have_snapshot()) {
      if (statistics_.discovery.started && !statistics_.discovery.ended)
        update_phase(statistics_.discovery, true);
      if (statistics_.refinement.started && !statistics_.refinement.ended)
        update_phase(statistics_.refinement, true);
    }
    return Reply::handled();
  }
  return e.signal == kTick || e.signal == kPause || e.signal == kResume || e.signal == kFaultSignal
             ? Reply::handled()
             : Reply::unhandled();
}

Reply SaeMission::safe_stop(const Event& e) {
  if (e.signal != kTick) return Reply::unhandled();
  send_stop_once(kSaePlannerSafety);
  return Reply::handled();
}

}  // namespace sae::fsm
