#include "fsm/missions/mission_machine.hpp"

#include "hal/support/enum_name.hpp"

namespace sae::fsm {

bool is_motion_failure(algos::MotionOutcome o) {
  return o == algos::MotionOutcome::failed_blocked || o == algos::MotionOutcome::failed_timeout ||
         o == algos::MotionOutcome::failed_no_progress || o == algos::MotionOutcome::rejected;
}

HsmOptions mission_machine_options(std::size_t max_nesting_depth) {
  HsmOptions o;
  o.max_nesting_depth = max_nesting_depth;
  o.event_queue_capacity = 4;
  return o;
}

const char* MissionMachine::signal_name(Signal signal) const {
  if (signal == kSignalInit) return "start";
  return enum_name(static_cast<MissionSignal>(signal), {"tick", "plan_ended", "fault"});
}

MissionMachine::MissionMachine(const StateSpec* states, std::size_t state_count,
                               StateId initial_state, const HsmOptions& machine_options)
    : machine_(states, state_count, initial_state, this, machine_options) {}

std::size_t MissionMachine::machine_bytes(const HsmOptions& machine_options,
                                          std::size_t transition_log_capacity,
                                          std::size_t max_path_points) {
  return Hsm::bytes_required(machine_options) + algos::Plan::bytes_required(max_path_points) +
         FixedVector<MissionTransition>::bytes_for(transition_log_capacity);
}

Status MissionMachine::start_machine(const Frame& frame, const algos::OccupancyGrid& geometry) {
  if (machine_.started()) return Status::error("reserve() called twice");
  if (geometry.cell_count() == 0) return Status::error("the snapshot geometry grid is empty");
  frame_ = frame;
  grid_width_ = geometry.width();
  grid_height_ = geometry.height();
  grid_resolution_m_ = geometry.resolution_m();
  grid_origin_ = geometry.origin();
  plan_.reserve(frame.max_path_points);
  log_.reserve_capacity(frame.transition_log_capacity);
  machine_.set_trace_hook(&MissionMachine::trace_hook, this);
  const Status s = machine_.start();
  if (!s) return s;
  MissionTransition t;
  t.signal = kSignalInit;
  t.to = machine_.current_state();
  t.reason = "start";
  log_.push_back(t);
  return Status::ok();
}

MissionState MissionMachine::state() const {
  if (machine_.is_in(frame_.done_state)) return MissionState::succeeded;
  if (machine_.is_in(frame_.fault_state)) return MissionState::failed;
  return MissionState::running;
}

void MissionMachine::trace_hook(void* context, const TraceRecord& record) {
  auto* self = static_cast<MissionMachine*>(context);
  if (record.kind != TraceKind::transition) return;
  MissionTransition t;
  t.time_ns = self->input_ ? self->input_->now_ns : 0;
  t.signal = record.signal;
  t.source = record.state;
  t.from = self->machine_.current_state();
  t.to = record.target;
  t.reason = record.reason;
  if (!self->log_.push_back(t)) ++self->log_dropped_;
}

bool MissionMachine::dispatch(const Event& e) {
  const std::size_t before = log_.size();
  const std::uint64_t transitions = machine_.transition_count();
  machine_.dispatch(e);
  if (machine_.transition_count() == transitions) return false;
  // The hook saw the target; the innermost state after the initial drills is known only now.
  if (log_.size() > before) log_.back().to = machine_.current_state();
  return true;
}

bool MissionMachine::input_ok(const char*& why) const {
  const char* problem = mission_input_problem(*input_, started_, last_now_ns_, grid_width_,
                                              grid_height_, grid_resolution_m_, grid_origin_);
  if (problem != nullptr) why = problem;
  return problem == nullptr;
}

bool MissionMachine::post_plan_end() {
  algos::MotionOutcome outcome = algos::MotionOutcome::idle;
  if (active_plan_id_ == 0 || !motion_plan_ended(*input_->motion, active_plan_id_, outcome))
    return false;
  active_plan_id_ = 0;
  return dispatch(Event::with(kPlanEnded, outcome));
}

void MissionMachine::tick(const MissionInput& input, MotionPort& motion) {
  input_ = &input;
  motion_ = &motion;
  plans_this_tick_ = 0;
  planning_slices_this_tick_ = 0;
  if (!machine_.started()) {
    fault_reason_ = termination_ = "not reserved";
    input_ = nullptr;
    motion_ = nullptr;
    return;
  }
  // Every snapshot's changes reach the planners' costmap, whichever tick they plan on.
  if (input.snapshot_is_new && input.snapshot != nullptr)
    explorer_.note_changes(input.snapshot->changed);
  const char* why = "";
  if (!input_ok(why)) {
    ++step_statistics().invalid_input_ticks;
    if (state() == MissionState::running &&
        ++invalid_ticks_ >= frame_.max_consecutive_invalid_inputs) {
      fault_reason_ = why;
      dispatch(Event::of(kFaultSignal));
    }
    input_ = nullptr;
    motion_ = nullptr;
    return;
  }
  invalid_ticks_ = 0;
  last_now_ns_ = input.now_ns;
  if (!started_) {
    started_ = true;
    on_first_tick();
  }
  before_steps();
  for (int step = 0; step < frame_.max_steps_per_tick; ++step) {
    const bool changed = post_mission_events() || post_plan_end() || dispatch(Event::of(kTick));
    if (!changed || plans_this_tick_ > 0 || state() != MissionState::running) break;
  }
  after_steps();
  input_ = nullptr;
  motion_ = nullptr;
}

void MissionMachine::reset_plan_step() {
  active_plan_id_ = 0;
  need_plan_ = true;
  plan_snapshot_ = 0;
}

bool MissionMachine::send_plan() {
  if (plans_this_tick_ > 0) return false;
  if (plan_.kind == algos::PlanKind::follow_path && !clear_path_start(snapshot().grid, plan_))
    return false;
  plan_.plan_id = next_plan_id_++;
  active_plan_id_ = plan_.plan_id;
  ++plans_this_tick_;
  ++step_statistics().plans_sent;
  motion_->send(plan_);
  return true;
}

void MissionMachine::send_rotation(double rotation_rad, double rate_rad_s, double yaw_tolerance_rad,
                                   std::uint32_t planner_id) {
  plan_.kind = algos::PlanKind::rotate_full_turn;
  plan_.path.clear();
  plan_.final_yaw_rad.reset();
  // Turns alternate in direction: the heading error a gyro's scale error makes is proportional
  // to the signed turn, so each turn undoes the last one's instead of adding to it. 40 turns one
  // way at the simulated 0.2 % (1 sigma) would put 0.5 rad into the heading.
  plan_.rotation_rad = rotation_sign_ * rotation_rad;
  plan_.rotation_rate_rad_s = rate_rad_s;
  plan_.yaw_tolerance_rad = yaw_tolerance_rad;
  plan_.position_tolerance_m = 0.1;
  plan_.timeout_s = 0.0;
  plan_.planner_id = planner_id;
  if (send_plan()) need_plan_ = false;
}

void MissionMachine::set_follow_path(bool final_yaw, double yaw_rad, double position_tolerance_m,
                                     double yaw_tolerance_rad) {
  plan_.kind = algos::PlanKind::follow_path;
  plan_.path.clear();
  for (const Point2& p : explorer_.path()) plan_.path.push_back(p);
  if (final_yaw)
    plan_.final_yaw_rad = yaw_rad;
  else
    plan_.final_yaw_rad.reset();
  plan_.position_tolerance_m = position_tolerance_m;
  plan_.yaw_tolerance_rad = yaw_tolerance_rad;
  plan_.timeout_s = 0.0;
}

void MissionMachine::set_path_plan(bool final_yaw, double yaw_rad, double position_tolerance_m,
                                   double yaw_tolerance_rad, std::uint32_t planner_id) {
  set_follow_path(final_yaw, yaw_rad, position_tolerance_m, yaw_tolerance_rad);
  plan_.rotation_rad = 0.0;
  plan_.rotation_rate_rad_s = 0.0;
  plan_.planner_id = planner_id;
}

void MissionMachine::send_stop_once(std::uint32_t planner_id) {
  if (stop_sent_ || input_ == nullptr) return;
  plan_.kind = algos::PlanKind::stop;
  plan_.path.clear();
  plan_.final_yaw_rad.reset();
  plan_.planner_id = planner_id;
  if (send_plan()) stop_sent_ = true;
}

bool MissionMachine::take_planning_slice() {
  if (planning_slices_this_tick_ > 0) return false;
  ++planning_slices_this_tick_;
  return true;
}

TravelPlanner::Progress MissionMachine::step_travel_plan(Point2 target, double snap_radius_m,
                                                         ReachableCells& reachable,
                                                         const TravelSlice& slice,
                                                         std::uint64_t& work_units) {
  if (!need_plan_ || plans_this_tick_ > 0) return TravelPlanner::Progress::running;
  const WorldSnapshot& snap = snapshot();
  if (!travel_.active()) {
    if (snap.sequence == 0 || snap.sequence == plan_snapshot_)
      return TravelPlanner::Progress::running;
    travel_.begin(target, snap_radius_m);
  }
  // The plan spans ticks, one slice each; the target of a step does not change meanwhile.
  if (!take_planning_slice()) return TravelPlanner::Progress::running;
  return travel_.step(explorer_, reachable, snap.grid, input_->pose, slice, work_units);
}

void MissionMachine::travel_plan_failed() {
  plan_snapshot_ = snapshot().sequence;
  ++step_statistics().planning_failures;
}

}  // namespace sae::fsm
