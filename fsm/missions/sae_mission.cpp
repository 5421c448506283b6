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
using algos::PlanKind;

bool is_failure(MotionOutcome o) {
  return o == MotionOutcome::failed_blocked || o == MotionOutcome::failed_timeout ||
         o == MotionOutcome::failed_no_progress || o == MotionOutcome::rejected;
}

HsmOptions machine_options() {
  HsmOptions o;
  o.max_nesting_depth = 4;
  o.event_queue_capacity = 4;
  return o;
}
}  // namespace

const StateSpec SaeMission::kStates[kStateCount] = {
    {"discovery", kTop, kLhAlc, &member_handler<&SaeMission::discovery>},
    {"lh_alc", kDiscovery, kHomeLighthouse, &member_handler<&SaeMission::lh_alc_state>},
    {"home_lighthouse", kLhAlc, kNoInitial, &member_handler<&SaeMission::home_lighthouse>},
    {"new_lighthouse", kLhAlc, kNoInitial, &member_handler<&SaeMission::new_lighthouse>},
    {"connect_travel", kLhAlc, kNoInitial, &member_handler<&SaeMission::connect_travel>},
    {"connect_rotate", kLhAlc, kNoInitial, &member_handler<&SaeMission::connect_rotate>},
    {"revisit_travel", kLhAlc, kNoInitial, &member_handler<&SaeMission::revisit_travel>},
    {"revisit_rotate", kLhAlc, kNoInitial, &member_handler<&SaeMission::revisit_rotate>},
    {"fe", kDiscovery, kExploring, &member_handler<&SaeMission::fe>},
    {"exploring", kFe, kNoInitial, &member_handler<&SaeMission::exploring>},
    {"return_home", kTop, kReturnHomeTravel, &member_handler<&SaeMission::return_home>},
    {"return_home_travel", kReturnHome, kNoInitial,
     &member_handler<&SaeMission::return_home_travel>},
    {"return_home_rotate", kReturnHome, kNoInitial,
     &member_handler<&SaeMission::return_home_rotate>},
    {"refinement", kTop, kGgsClockwise, &member_handler<&SaeMission::refinement>},
    {"ggs_clockwise", kRefinement, kNoInitial, &member_handler<&SaeMission::ggs_tour>},
    {"ggs_anticlockwise", kRefinement, kNoInitial, &member_handler<&SaeMission::ggs_tour>},
    {"final_return", kTop, kFinalReturnTravel, &member_handler<&SaeMission::final_return>},
    {"final_return_travel", kFinalReturn, kNoInitial,
     &member_handler<&SaeMission::final_return_travel>},
    {"final_return_rotate", kFinalReturn, kNoInitial,
     &member_handler<&SaeMission::final_return_rotate>},
    {"done", kTop, kNoInitial, &member_handler<&SaeMission::done>},
    {"paused", kTop, kNoInitial, &member_handler<&SaeMission::paused>},
    {"fault", kTop, kSafeStop, &member_handler<&SaeMission::fault>},
    {"safe_stop", kFault, kNoInitial, &member_handler<&SaeMission::safe_stop>},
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

SaeMission::SaeMission() : machine_(kStates, kStateCount, kDiscovery, this, machine_options()) {}

std::size_t SaeMission::bytes_required(const ExplorationOptions& x, const SaeOptions& o,
                                       const algos::OccupancyGrid& g) {
  return FrontierExplorer::bytes_required(x.explorer, g) +
         GgsPlanner::bytes_required(ggs_options(o), g.cell_count()) +
         LighthouseRegistry::bytes_required(lighthouse_options(o)) +
         Hsm::bytes_required(machine_options()) +
         algos::Plan::bytes_required(x.explorer.max_path_points) +
         FixedVector<SaeTransition>::bytes_for(o.transition_log_capacity);
}

Status SaeMission::reserve(const ExplorationOptions& exploration, const SaeOptions& options,
                           const algos::OccupancyGrid& geometry) {
  Status s = exploration.validate();
  if (!s) return s.with_context("sae");
  s = options.validate();
  if (!s) return s;
  if (geometry.cell_count() == 0)
    return Status::error("sae mission: the snapshot geometry grid is empty");
  if (machine_.started()) return Status::error("sae mission: reserve() called twice");
  exploration_ = exploration;
  options_ = options;
  grid_width_ = geometry.width();
  grid_height_ = geometry.height();
  grid_resolution_m_ = geometry.resolution_m();
  grid_origin_ = geometry.origin();
  s = explorer_.reserve(exploration.explorer, geometry);
  if (!s) return s.with_context("sae mission");
  s = goal_loop_.configure(exploration.goal_loop);
  if (!s) return s.with_context("sae mission");
  s = ggs_.reserve(ggs_options(options), geometry.cell_count());
  if (!s) return s.with_context("sae mission");
  s = lighthouses_.reserve(lighthouse_options(options));
  if (!s) return s.with_context("sae mission");
  alc_.configure(options.alc);
  plan_.reserve(exploration.explorer.max_path_points);
  log_.reserve_capacity(options.transition_log_capacity);
  bytes_ = bytes_required(exploration, options, geometry);
  machine_.set_trace_hook(&SaeMission::trace_hook, this);
  s = machine_.start();
  if (!s) return s.with_context("sae mission");
  SaeTransition t;
  t.signal = kSignalInit;
  t.to = machine_.current_state();
  t.reason = "start";
  log_.push_back(t);
  return Status::ok();
}

MissionState SaeMission::state() const {
  if (machine_.is_in(kDone)) return MissionState::succeeded;
  if (machine_.is_in(kFault)) return MissionState::failed;
  return MissionState::running;
}

double SaeMission::now_s() const { return input_ ? hal::to_seconds(input_->now_ns) : 0.0; }

void SaeMission::trace_hook(void* context, const TraceRecord& record) {
  auto* self = static_cast<SaeMission*>(context);
  if (record.kind != TraceKind::transition) return;
  SaeTransition t;
  t.time_ns = self->input_ ? self->input_->now_ns : 0;
  t.signal = record.signal;
  t.source = record.state;
  t.from = self->machine_.current_state();
  t.to = record.target;
  t.reason = record.reason;
  if (!self->log_.push_back(t)) ++self->log_dropped_;
}

void SaeMission::dispatch(const Event& e) {
  const std::size_t before = log_.size();
  const std::uint64_t transitions = machine_.transition_count();
  machine_.dispatch(e);
  // The hook saw the target; the innermost state after the initial drills is known only now.
  if (machine_.transition_count() != transitions && log_.size() > before)
    log_.back().to = machine_.current_state();
}

bool SaeMission::input_ok(const char*& why) const {
  const char* problem = mission_input_problem(*input_, started_, last_now_ns_, grid_width_,
                                              grid_height_, grid_resolution_m_, grid_origin_);
  if (problem != nullptr) why = problem;
  return problem == nullptr;
}

void SaeMission::tick(const MissionInput& input, MotionPort& motion) {
  input_ = &input;
  motion_ = &motion;
  plans_this_tick_ = 0;
  planning_slices_this_tick_ = 0;
  // Every snapshot's changes reach the planners' costmap, whichever tick they plan on.
  if (input.snapshot_is_new && input.snapshot != nullptr)
    explorer_.note_changes(input.snapshot->changed);
  const bool terminal = state() != MissionState::running;
  const char* why = "";
  if (!input_ok(why)) {
    ++statistics_.invalid_input_ticks;
    if (!terminal && ++invalid_ticks_ >= options_.max_consecutive_invalid_inputs) {
      fault_reason_ = why;
      dispatch(Event::of(kFaultSignal));
    }
    input_ = nullptr;
    motion_ = nullptr;
    return;
  }
  invalid_ticks_ = 0;
  last_now_ns_ = input.now_ns;
  const double now = now_s();
  if (!started_) {
    started_ = true;
    start_s_ = now;
    alc_.start(now);
  }
  const WorldSnapshot& snap = *input.snapshot;
  if (snap.sequence != 0 && !statistics_.discovery.started) start_phase(statistics_.discovery);
  if (snap.sequence != 0 && snap.sequence != last_sequence_) {
    last_sequence_ = snap.sequence;
    statistics_.work_units += lighthouses_.refresh(snap.keyframes);
    if (machine_.is_in(kDiscovery)) update_reference();
  }
  alc_.update_watch(snap.loop_closures, now, lighthouses_);

  if (pending_pause_) {
    pending_pause_ = false;
    dispatch(Event::of(kPause));
  }
  if (pending_resume_) {
    pending_resume_ = false;
    resuming_ = true;
    dispatch(Event::of(kResume));
    resuming_ = false;
  }
  if (machine_.is_in(kPaused)) ++statistics_.paused_ticks;
  for (int step = 0; step < options_.max_steps_per_tick; ++step) {
    const std::uint64_t before = machine_.transition_count();
    dispatch(Event::of(kTick));
    if (machine_.transition_count() == before || plans_this_tick_ > 0 ||
        state() != MissionState::running)
      break;
  }
  if (statistics_.discovery.started && !statistics_.discovery.ended)
    update_phase(statistics_.discovery, false);
  if (statistics_.refinement.started && !statistics_.refinement.ended)
    update_phase(statistics_.refinement, false);
  input_ = nullptr;
  motion_ = nullptr;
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
  active_plan_id_ = 0;
  need_plan_ = true;
  step_failures_ = 0;
  plan_snapshot_ = 0;
  rotation_done_ = false;
}

bool SaeMission::on_entry(const Event& e) {
  if (e.signal != kSignalEntry) return false;
  if (resuming_) {
    // Back from Paused: the plan was cancelled; the step keeps its progress and re-plans.
    active_plan_id_ = 0;
    need_plan_ = true;
  } else {
    begin_step();
  }
  return true;
}

bool SaeMission::plan_ended(MotionOutcome& outcome) {
  if (active_plan_id_ == 0 || !motion_plan_ended(*input_->motion, active_plan_id_, outcome))
    return false;
  active_plan_id_ = 0;
  return true;
}

bool SaeMission::path_clear() { return clear_path_start(input_->snapshot->grid, plan_); }

bool SaeMission::send_plan() {
  if (plans_this_tick_ > 0) return false;
  if (plan_.kind == PlanKind::follow_path && !path_clear()) return false;
  plan_.plan_id = next_plan_id_++;
  active_plan_id_ = plan_.plan_id;
  ++plans_this_tick_;
  ++statistics_.plans_sent;
  motion_->send(plan_);
  return true;
}

TravelSlice SaeMission::travel_slice() const {
  TravelSlice slice;
  slice.max_expansions = exploration_.goal_loop.search_expansions_per_tick;
  slice.max_cells = exploration_.explorer.costmap_cells_per_step;
  return slice;
}

bool SaeMission::take_planning_slice() {
  if (planning_slices_this_tick_ > 0) return false;
  ++planning_slices_this_tick_;
  return true;
}

TravelPlanner::Progress SaeMission::plan_travel_slice() {
  const WorldSnapshot& snap = *input_->snapshot;
  const TravelPlanner::Progress progress = travel_.step(
      explorer_, ggs_.reachable(), snap.grid, input_->pose, travel_slice(), statistics_.work_units);
  if (progress == TravelPlanner::Progress::found) {
    explorer_.start_path_at(input_->pose.position());
    plan_.path.clear();
    for (const Point2& p : explorer_.path()) plan_.path.push_back(p);
    if (plan_.path.empty()) return TravelPlanner::Progress::failed;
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

SaeMission::StepResult SaeMission::drive_rotation(double rotation_rad) {
  MotionOutcome outcome;
  if (plan_ended(outcome)) {
    if (outcome == MotionOutcome::reached) {
      consecutive_failures_ = 0;
      rotation_sign_ = -rotation_sign_;
      return StepResult::done;
    }
    if (is_failure(outcome)) {
      ++statistics_.motion_failures;
      ++consecutive_failures_;
      const StepResult r = on_plan_failure(options_.max_step_attempts);
      if (r != StepResult::running) {
        rotation_sign_ = -rotation_sign_;
        return r;
      }
    }
    need_plan_ = true;  // a retry, or preempted/cancelled by someone else (not a failure)
  }
  if (!need_plan_) return StepResult::running;
  plan_.kind = PlanKind::rotate_full_turn;
  plan_.path.clear();
  plan_.final_yaw_rad.reset();
  // Turns alternate in direction (the home lighthouse's anticlockwise, the next clockwise, ...):
  // the heading error a gyro's scale error makes is proportional to the signed turn, so each
  // turn undoes the last one's instead of adding to it. 40 turns one way at the simulated 0.2 %
  // (1 sigma) would put 0.5 rad into the heading.
  plan_.rotation_rad = rotation_sign_ * rotation_rad;
  plan_.rotation_rate_rad_s = options_.rotation_rate_rad_s;
  plan_.yaw_tolerance_rad = options_.rotation_yaw_tolerance_rad;
  plan_.position_tolerance_m = 0.1;
  plan_.timeout_s = 0.0;
  plan_.planner_id = kSaePlannerLighthouse;
  if (send_plan()) need_plan_ = false;
  return StepResult::running;
}

SaeMission::StepResult SaeMission::drive_travel(Point2 target, bool final_yaw, double yaw_rad,
                                                double tolerance_m, std::uint32_t planner_id,
                                                int max_attempts) {
  MotionOutcome outcome;
  if (plan_ended(outcome)) {
    if (outcome == MotionOutcome::reached) {
      consecutive_failures_ = 0;
      return StepResult::done;
    }
    if (is_failure(outcome)) {
      ++statistics_.motion_failures;
      ++consecutive_failures_;
      const StepResult r = on_plan_failure(max_attempts);
      if (r != StepResult::running) return r;
    } else {
      need_plan_ = true;
    }
  }
  if (!need_plan_ || plans_this_tick_ > 0) return StepResult::running;
  const WorldSnapshot& snap = *input_->snapshot;
  if (!travel_.active()) {
    if (snap.sequence == 0 || snap.sequence == plan_snapshot_) return StepResult::running;
    travel_.begin(target, options_.ggs_snap_radius_m);
  }
  // The plan spans ticks, one slice each; the target of a step does not change meanwhile.
  if (!take_planning_slice()) return StepResult::running;
  const TravelPlanner::Progress progress = plan_travel_slice();
  if (progress == TravelPlanner::Progress::running) return StepResult::running;
  if (progress == TravelPlanner::Progress::failed) {
    // The same snapshot gives the same answer: retry on the next one.
    plan_snapshot_ = snap.sequence;
    ++statistics_.planning_failures;
    if (active_plan_id_ == 0) motion_->cancel();
    return on_plan_failure(max_attempts);
  }
  plan_.kind = PlanKind::follow_path;
  if (final_yaw)
    plan_.final_yaw_rad = yaw_rad;
  else
    plan_.final_yaw_rad.reset();
  plan_.rotation_rad = 0.0;
  plan_.rotation_rate_rad_s = 0.0;
  plan_.position_tolerance_m = tolerance_m;
  plan_.yaw_tolerance_rad = exploration_.home_yaw_tolerance_rad;
  plan_.timeout_s = 0.0;
  plan_.planner_id = planner_id;
  if (send_plan()) {
    need_plan_ = false;
  } else {
    plan_snapshot_ = snap.sequence;
    ++statistics_.planning_failures;
    return on_plan_failure(max_attempts);
  }
  return StepResult::running;
}

void SaeMission::rotation_finished() {
  rotation_done_ = true;
  rotation_end_ns_ = input_->now_ns;
}

bool SaeMission::rotation_snapshot_ready() const {
  // The last rotation keyframes reach the snapshot only with the next snapshot after the end.
  return input_->snapshot->stamp_ns >= rotation_end_ns_ ||
         hal::to_seconds(input_->now_ns - rotation_end_ns_) >= options_.snapshot_wait_s;
}

std::int64_t SaeMission::newest_keyframe_id() const {
  std::int64_t newest = -1;
  if (input_ == nullptr || input_->snapshot == nullptr) return newest;
  for (const SnapshotKeyframe& k : input_->snapshot->keyframes)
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

Reply SaeMission::active_common(const Event& e) {
  if (e.signal == kPause) {
    saved_leaf_ = machine_.current_state();
    return Reply::transition_to(kPaused, "pause command");
  }
  if (e.signal == kFaultSignal) return Reply::transition_to(kFault, fault_reason_);
  return Reply::unhandled();
}

// --- Discovery ---------------------------------------------------------------------------------

Reply SaeMission::discovery(const Event& e) { return active_common(e); }
Reply SaeMission::lh_alc_state(const Event&) { return Reply::unhandled(); }
Reply SaeMission::fe(const Event&) { return Reply::unhandled(); }

Reply SaeMission::home_lighthouse(const Event& e) {
  if (on_entry(e)) return Reply::handled();
  if (e.signal != kTick) return Reply::unhandled();
  if (input_->snapshot->sequence == 0) return Reply::handled();
  if (!rotation_done_) {
    const StepResult r = drive_rotation(options_.home_rotation_rad());
    if (consecutive_failures_ >= options_.max_consecutive_motion_failures)
      return to_fault("repeated motion failures");
    if (r == StepResult::running) return Reply::handled();
    rotation_finished();
    if (r == StepResult::abandoned) {
      // Home must exist for the returns: made of whatever keyframes exist.
      if (lighthouses_.add(input_->snapshot->keyframes, -1, input_->pose.position(), now_s()) ==
          LighthouseAddResult::added_fallback)
        ++statistics_.lighthouses_without_keyframes;
      return Reply::transition_to(
          kExploring, "home rotation failed: home lighthouse from the keyframes so far");
    }
  }
  if (!rotation_snapshot_ready()) return Reply::handled();
  if (lighthouses_.add(input_->snapshot->keyframes, -1, input_->pose.position(), now_s()) ==
      LighthouseAddResult::added_fallback)
    ++statistics_.lighthouses_without_keyframes;
  update_reference();
  return Reply::transition_to(kExploring, "home lighthouse created: LH-ALC yields to FE");
}

Reply SaeMission::new_lighthouse(const Event& e) {
  if (on_entry(e)) {
    if (!resuming_) keyframe_marker_ = newest_keyframe_id();
    return Reply::handled();
  }
  if (e.signal != kTick) return Reply::unhandled();
  if (!rotation_done_) {
    const StepResult r = drive_rotation(options_.lighthouse_rotation_rad());
    if (consecutive_failures_ >= options_.max_consecutive_motion_failures)
      return to_fault("repeated motion failures");
    if (r == StepResult::running) return Reply::handled();
    if (r == StepResult::abandoned)
      return Reply::transition_to(kExploring, "lighthouse rotation failed: FE resumes");
    rotation_finished();
  }
  if (!rotation_snapshot_ready()) return Reply::handled();
  std::size_t index = 0;
  const LighthouseAddResult added = lighthouses_.add(input_->snapshot->keyframes, keyframe_marker_,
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
  if (e.signal != kTick) return Reply::unhandled();
  const StepResult r = drive_travel(lighthouses_[lighthouse].position, false, 0.0,
                                    options_.lighthouse_position_tolerance_m, kSaePlannerLighthouse,
                                    options_.max_step_attempts);
  if (consecutive_failures_ >= options_.max_consecutive_motion_failures)
    return to_fault("repeated motion failures");
  if (r == StepResult::abandoned) return Reply::transition_to(kExploring, failed_reason);
  if (r == StepResult::done) return Reply::transition_to(rotate_state, arrived_reason);
  return Reply::handled();
}

Reply SaeMission::lighthouse_rotate(const Event& e, VisitKind kind, std::size_t lighthouse,
                                    const char* failed_reason, bool connect_when_done,
                                    const char* done_reason) {
  if (on_entry(e)) {
    if (!resuming_ && input_ != nullptr)
      alc_.begin_watch(kind, lighthouse, input_->snapshot->loop_closures, lighthouses_);
    return Reply::handled();
  }
  if (e.signal != kTick) return Reply::unhandled();
  const StepResult r = drive_rotation(options_.lighthouse_rotation_rad());
  if (consecutive_failures_ >= options_.max_consecutive_motion_failures)
    return to_fault("repeated motion failures");
  if (r == StepResult::running) return Reply::handled();
  alc_.end_watch_rotation(now_s());
  if (r == StepResult::abandoned) return Reply::transition_to(kExploring, failed_reason);
  if (connect_when_done) lighthouses_.connect(connect_from_, connect_to_, now_s());
  return Reply::transition_to(kExploring, done_reason);
}

Reply SaeMission::connect_travel(const Event& e) {
  return lighthouse_travel(e, connect_to_, "connect travel failed: FE resumes", kConnectRotate,
                           "at the earlier lighthouse: rotate to connect");
}

Reply SaeMission::connect_rotate(const Event& e) {
  return lighthouse_rotate(e, VisitKind::connect, connect_to_,
                           "connect rotation failed: FE resumes", true,
                           "lighthouses connected: FE resumes");
}

Reply SaeMission::revisit_travel(const Event& e) {
  return lighthouse_travel(e, revisit_target_, "revisit travel failed: FE resumes", kRevisitRotate,
                           "at the lighthouse: rotate for a loop closure");
}

Reply SaeMission::revisit_rotate(const Event& e) {
  return lighthouse_rotate(e, revisit_kind_, revisit_target_, "revisit rotation failed: FE resumes",
                           false, "revisit done: FE resumes");
}

Reply SaeMission::exploring(const Event& e) {
  if (e.signal == kSignalEntry) {
    active_plan_id_ = 0;
    // The goal plan was preempted (or cancelled by the pause): the loop starts afresh.
    goal_loop_.enter(explorer_, now_s());
    if (input_ != nullptr && input_->snapshot != nullptr) alc_.mark_seen(*input_->snapshot);
    return Reply::handled();
  }
  if (e.signal == kSignalExit) {
    // The travel steps plan on the same costmap and search: a sliced evaluation cannot go on.
    explorer_.abandon_evaluation();
    return Reply::handled();
  }
  if (e.signal != kTick) return Reply::unhandled();
  const double now = now_s();
  const WorldSnapshot& snap = *input_->snapshot;
  if (now - start_s_ >= options_.max_discovery_s)
    return Reply::transition_to(kReturnHome, "discovery time limit");

  if (snap.sequence != 0) {
    const AlcDecision d = alc_.evaluate(snap, now, lighthouses_, reference_valid_, reference_id_);
    if (d.trigger == AlcTrigger::view_score)
      return Reply::transition_to(
          kNewLighthouse, "view score above threshold, no lighthouse within spacing: create one");
    if (d.trigger == AlcTrigger::uncertainty || d.trigger == AlcTrigger::timer) {
      const NearestLighthouse n = lighthouses_.nearest(input_->pose.position());
      if (n.found) {
        alc_.accept(d.trigger, now);
        revisit_target_ = n.index;
        revisit_kind_ =
            d.trigger == AlcTrigger::timer ? VisitKind::alc_timer : VisitKind::alc_uncertainty;
        return Reply::transition_to(
            kRevisitTravel,
            d.trigger == AlcTrigger::timer
                ? "ALC timer: revisit the closest lighthouse"
                : "relative uncertainty above threshold: revisit the closest lighthouse");
      }
    }
  }

  MotionOutcome outcome;
  if (plan_ended(outcome)) {
    if (outcome == MotionOutcome::reached) consecutive_failures_ = 0;
    if (goal_loop_.plan_ended(outcome, explorer_, snap.grid, now)) {
      ++statistics_.motion_failures;
      if (++consecutive_failures_ >= options_.max_consecutive_motion_failures)
        return to_fault("repeated motion failures");
    }
  }
  const bool may_plan = snap.sequence != 0 && plans_this_tick_ == 0;
  switch (
      goal_loop_.tick(explorer_, snap.grid, input_->pose, now, may_plan, statistics_.work_units)) {
    case GoalLoopAction::none:
    case GoalLoopAction::goal_kept:
      return Reply::handled();
    case GoalLoopAction::send_goal:
      plan_.kind = PlanKind::follow_path;
      plan_.path.clear();
      for (const Point2& p : explorer_.path()) plan_.path.push_back(p);
      plan_.final_yaw_rad = explorer_.goal().pose.yaw;
      plan_.rotation_rad = 0.0;
      plan_.rotation_rate_rad_s = 0.0;
      plan_.position_tolerance_m = exploration_.goal_position_tolerance_m;
      plan_.yaw_tolerance_rad = options_.goal_yaw_tolerance_rad;
      plan_.timeout_s = 0.0;
      plan_.planner_id = kSaePlannerFrontier;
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

Reply SaeMission::return_home(const Event& e) { return active_common(e); }

// Travel home and rotate there: shared by ReturnHome and FinalReturn, which differ only in the
// final yaw, the visit kind recorded for the loop-closure watch and where they go next.
Reply SaeMission::home_travel(const Event& e, bool final_yaw, const char* failure,
                              StateId rotate_state, const char* reached_reason,
                              bool refine_on_failure) {
  if (on_entry(e)) return Reply::handled();
  if (e.signal != kTick) return Reply::unhandled();
  const StepResult r =
      drive_travel(home_position(), final_yaw, 0.0, exploration_.home_position_tolerance_m,
                   kSaePlannerHome, exploration_.max_home_attempts);
  const bool stuck = consecutive_failures_ >= options_.max_consecutive_motion_failures;
  if (stuck || r == StepResult::abandoned) {
    // The return home between the phases only closes the loop at the home lighthouse; GGS's tour
    // starts from wherever the robot is, leaves it elsewhere, and the final return then tries
    // again from there (aws_bookstore seed 3 stopped 13.7 m from home with its map complete).
    if (refine_on_failure) {
      consecutive_failures_ = 0;
      ++statistics_.home_returns_abandoned;
      return Reply::transition_to(kRefinement, stuck ? "return home abandoned after repeated "
                                                       "motion failures: refinement starts"
                                                     : "return home abandoned: refinement starts");
    }
    return to_fault(stuck ? "repeated motion failures" : failure);
  }
  if (r == StepResult::done) return Reply::transition_to(rotate_state, reached_reason);
  return Reply::handled();
}

Reply SaeMission::home_rotate(const Event& e, VisitKind visit, StateId next_state,
                              const char* done_reason, const char* failed_reason) {
  if (on_entry(e)) {
    if (!resuming_ && input_ != nullptr)
      alc_.begin_watch(visit, 0, input_->snapshot->loop_closures, lighthouses_);
    return Reply::handled();
  }
  if (e.signal != kTick) return Reply::unhandled();
  const StepResult r = drive_rotation(options_.lighthouse_rotation_rad());
  if (consecutive_failures_ >= options_.max_consecutive_motion_failures)
    return to_fault("repeated motion failures");
  if (r == StepResult::running) return Reply::handled();
  alc_.end_watch_rotation(now_s());
  return Reply::transition_to(next_state, r == StepResult::done ? done_reason : failed_reason);
}

Reply SaeMission::return_home_travel(const Event& e) {
  return home_travel(e, false, "return home failed", kReturnHomeRotate,
                     "home reached: rotate at the home lighthouse", true);
}

Reply SaeMission::return_home_rotate(const Event& e) {
  return home_rotate(e, VisitKind::home_return, kRefinement,
                     "at the home lighthouse: refinement starts",
                     "home rotation failed: refinement starts");
}

// --- Refinement --------------------------------------------------------------------------------

Reply SaeMission::refinement(const Event& e) {
  if (e.signal == kSignalEntry && !resuming_) {
    route_planned_ = false;
    route_stage_ = RouteStage::costmap;
    route_started_ = false;
    leg_ = 0;
    if (input_ != nullptr && input_->snapshot != nullptr) {
      update_phase(statistics_.discovery, true);
      start_phase(statistics_.refinement);
      statistics_.exploration_time_without_ggs_s = now_s() - start_s_;
    }
    return Reply::handled();
  }
  return active_common(e);
}

Reply SaeMission::ggs_tour(const Event& e) {
  if (on_entry(e)) return Reply::handled();
  if (e.signal != kTick) return Reply::unhandled();
  const bool clockwise = machine_.current_state() == kGgsClockwise;
  if (!route_planned_) {
    const WorldSnapshot& snap = *input_->snapshot;
    if (snap.sequence == 0 || !take_planning_slice()) return Reply::handled();
    if (route_stage_ == RouteStage::costmap) {
      // The explorer's costmap brought up to this snapshot (a trivial plan to the robot itself).
      algos::SearchStatus status = algos::SearchStatus::idle;
      const bool done =
          route_started_
              ? explorer_.continue_plan(exploration_.goal_loop.search_expansions_per_tick,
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
  }
  const std::size_t end = clockwise ? ggs_.clockwise_points() : ggs_.route().size();
  if (leg_ >= end) {
    if (clockwise)
      return Reply::transition_to(kGgsAnticlockwise, "GGS clockwise tour done: anticlockwise");
    return Reply::transition_to(kFinalReturn, "GGS tour done: final return home");
  }
  // A leg that ends lets the next one start in the same tick.
  while (leg_ < end) {
    const StepResult r =
        drive_travel(ggs_.route()[leg_], false, 0.0, options_.ggs_position_tolerance_m,
                     kSaePlannerGgs, options_.max_step_attempts);
    if (consecutive_failures_ >= options_.max_consecutive_motion_failures) {
      // GGS is a refinement: give it up and still try the final return (which faults if it
      // fails too) rather than stopping away from home.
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
  }
  if (clockwise)
    return Reply::transition_to(kGgsAnticlockwise, "GGS clockwise tour done: anticlockwise");
  return Reply::transition_to(kFinalReturn, "GGS tour done: final return home");
}

// --- FinalReturn, Done, Paused, Fault ----------------------------------------------------------

Reply SaeMission::final_return(const Event& e) { return active_common(e); }

Reply SaeMission::final_return_travel(const Event& e) {
  return home_travel(e, true, "final return home failed", kFinalReturnRotate,
                     "home reached: final rotation", false);
}

Reply SaeMission::final_return_rotate(const Event& e) {
  return home_rotate(e, VisitKind::final_return, kDone, "final global correction at home",
                     "final rotation failed: done at home");
}

Reply SaeMission::done(const Event& e) {
  if (e.signal == kSignalEntry) {
    termination_ = "mission complete";
    if (input_ != nullptr && input_->snapshot != nullptr) {
      alc_.flush_watch(input_->snapshot->loop_closures, lighthouses_);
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
  if (e.signal == kResume) {
    const StateId target = saved_leaf_;
    return Reply::transition_to(target, "resume command");
  }
  if (e.signal == kFaultSignal) return Reply::transition_to(kFault, fault_reason_);
  return e.signal == kTick || e.signal == kPause ? Reply::handled() : Reply::unhandled();
}

Reply SaeMission::fault(const Event& e) {
  if (e.signal == kSignalEntry) {
    termination_ = fault_reason_;
    if (motion_ != nullptr) motion_->cancel();
    active_plan_id_ = 0;
    stop_sent_ = false;
    if (input_ != nullptr && input_->snapshot != nullptr) {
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
  if (!stop_sent_ && input_ != nullptr) {
    plan_.kind = PlanKind::stop;
    plan_.path.clear();
    plan_.final_yaw_rad.reset();
    plan_.planner_id = kSaePlannerSafety;
    if (send_plan()) stop_sent_ = true;
  }
  return Reply::handled();
}

}  // namespace sae::fsm
