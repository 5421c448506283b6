#pragma once
// What the SAE and the navigation missions share: a state machine (hsm.hpp) driven by events
// posted for what happened, the tick that turns the engine's input into those events, the
// transition log, and the plan bookkeeping of their travel and rotation steps.
//
// The tick, in order (MissionMachine::tick):
//   1. the snapshot's changes reach the explorer's costmap (whichever tick it plans on);
//   2. unusable input (mission_input_problem) is counted; max_consecutive_invalid_inputs in a
//      row post kFaultSignal; nothing else runs that tick;
//   3. the mission's own bookkeeping and commands (before_steps: SAE's lighthouses, its pause
//      and resume);
//   4. up to max_steps_per_tick steps, each posting, in this order and only until one of them
//      makes the machine change state: the mission's own events (post_mission_events: SAE's
//      discovery time limit and LH-ALC triggers), kPlanEnded when the motion planner has ended
//      the plan the mission waits for, then kTick, the periodic time event on which the active
//      step does one slice of planning work or sends its plan. Another step follows only after a
//      change of state that sent no plan, so that a state entered this tick acts in this tick.
//   5. after_steps (SAE's phase books).
// At most one plan is sent per tick. No allocation after start_machine().
#include <cstddef>
#include <cstdint>

#include "algos/motion/plan.hpp"
#include "fsm/hsm/hsm.hpp"
#include "fsm/missions/mission.hpp"
#include "fsm/planners/frontier_explorer.hpp"
#include "fsm/planners/travel_planner.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/status.hpp"

namespace sae::fsm {

// One change of state, as the log keeps it.
struct MissionTransition {
  hal::TimeNs time_ns = 0;
  Signal signal = kFirstUserSignal;
  StateId source = kTop;  // the state whose handler took the transition
  StateId from = kTop;    // innermost state before (kTop: the start)
  StateId to = kTop;      // innermost state after, initial drills included
  const char* reason = "";
};

// The signals every mission machine posts; a mission's own begin at kFirstMissionSignal.
enum MissionSignal : Signal {
  kTick = kFirstUserSignal,  // the periodic time event: a slice of work, a plan to send
  kPlanEnded,                // the plan the mission waited for ended: payload algos::MotionOutcome
  kFaultSignal,              // the input stayed unusable: fault_reason() says why
  kFirstMissionSignal
};

// The counts every mission's steps keep (part of each mission's statistics).
struct StepStatistics {
  std::uint64_t plans_sent = 0;
  std::uint64_t motion_failures = 0;
  std::uint64_t planning_failures = 0;  // no path, no reachable cell, a path through an obstacle
  std::uint64_t invalid_input_ticks = 0;
};

bool is_motion_failure(algos::MotionOutcome outcome);
// A mission machine's HSM options: its nesting depth, and a queue of 4 (the missions post from
// the tick, not from handlers, so events never wait in it for long).
HsmOptions mission_machine_options(std::size_t max_nesting_depth);

class MissionMachine : public Mission {
 public:
  void tick(const MissionInput& input, MotionPort& motion) final;
  MissionState state() const override;
  const char* termination() const override { return termination_; }

  const Hsm& machine() const { return machine_; }
  StateId current_state() const { return machine_.current_state(); }
  const char* state_name(StateId s) const { return machine_.name_of(s); }
  // The transition log, oldest first (the first transition_log_capacity transitions are kept).
  std::size_t transition_count() const { return log_.size(); }
  const MissionTransition& transition(std::size_t i) const { return log_[i]; }
  std::uint64_t transitions_dropped() const { return log_dropped_; }
  const char* fault_reason() const { return fault_reason_; }
  // The event a logged transition was taken on ("start", "tick", "plan_ended", "fault" or one of
  // the mission's own), for logs and tests.
  virtual const char* signal_name(Signal signal) const;

 protected:
  // How a mission's tick is framed (fixed at start_machine()).
  struct Frame {
    StateId done_state = kTop;   // MissionState::succeeded while in it
    StateId fault_state = kTop;  // MissionState::failed while in it
    int max_steps_per_tick = 1;
    int max_consecutive_invalid_inputs = 1;
    std::size_t transition_log_capacity = 1;
    std::size_t max_path_points = 1;
  };

  MissionMachine(const StateSpec* states, std::size_t state_count, StateId initial_state,
                 const HsmOptions& machine_options);
  // Bytes of the machine, the plan and the log.
  static std::size_t machine_bytes(const HsmOptions& machine_options,
                                   std::size_t transition_log_capacity,
                                   std::size_t max_path_points);
  // Start-up: remembers the snapshot geometry, reserves the plan and the log, starts the machine
  // and logs the start.
  Status start_machine(const Frame& frame, const algos::OccupancyGrid& geometry);
  bool machine_reserved() const { return machine_.started(); }

  // The tick's hooks, in the order of the header comment.
  virtual StepStatistics& step_statistics() = 0;
  virtual void on_first_tick() {}
  virtual void before_steps() {}
  // Posts the mission's own events of one step; true when one of them changed the state.
  virtual bool post_mission_events() { return false; }
  virtual void after_steps() {}

  // Dispatches, fixing the logged innermost state after the initial drills; true when the event
  // made the machine change state.
  bool dispatch(const Event& event);

  // Steps: a plan in flight is `active_plan_id_`; `need_plan_` asks the step's kTick for a plan.
  void reset_plan_step();
  // Sends plan_ (a path whose start leaves the robot's own occupied cells), at most one a tick.
  bool send_plan();
  // A full in-place turn; `need_plan_` cleared when sent.
  void send_rotation(double rotation_rad, double rate_rad_s, double yaw_tolerance_rad,
                     std::uint32_t planner_id);
  // The explorer's path into plan_ as a path to follow, the turn fields left as they are.
  void set_follow_path(bool final_yaw, double yaw_rad, double position_tolerance_m,
                       double yaw_tolerance_rad);
  // set_follow_path, with no turn, for `planner_id`.
  void set_path_plan(bool final_yaw, double yaw_rad, double position_tolerance_m,
                     double yaw_tolerance_rad, std::uint32_t planner_id);
  // The name of one of the mission's own signals, `names` in the order of its signals from
  // kFirstMissionSignal; the machine's names (signal_name) for the others.
  template <std::size_t N>
  const char* own_signal_name(Signal signal, const char* const (&names)[N]) const {
    const std::size_t index = static_cast<std::size_t>(signal - kFirstMissionSignal);
    return signal >= kFirstMissionSignal && index < N ? names[index]
                                                      : MissionMachine::signal_name(signal);
  }
  // The kPlanEnded event's outcome.
  static algos::MotionOutcome plan_outcome(const Event& e) {
    return e.payload_as<algos::MotionOutcome>();
  }
  // SafeStop's one stop plan (sent on the first tick it can be; stop_sent_ then holds).
  void send_stop_once(std::uint32_t planner_id);
  // One sliced planning step a tick, whichever state asks first.
  bool take_planning_slice();
  // A travel step's planning on kTick, a slice a tick while a plan is wanted and none was sent
  // this tick: begins the plan to `target` on a snapshot newer than the last failure's and steps
  // it. `running` while there is nothing to act on yet.
  TravelPlanner::Progress step_travel_plan(Point2 target, double snap_radius_m,
                                           ReachableCells& reachable, const TravelSlice& slice,
                                           std::uint64_t& work_units);
  // A travel plan that could not be made or sent: counted, and tried again on a new snapshot only
  // (the same snapshot gives the same answer).
  void travel_plan_failed();
  double now_s() const { return input_ ? hal::to_seconds(input_->now_ns) : 0.0; }
  const WorldSnapshot& snapshot() const { return *input_->snapshot; }
  bool have_snapshot() const { return input_ != nullptr && input_->snapshot != nullptr; }

  Hsm machine_;
  // The costmap and sliced A* every step plans on (each mission reserves it with its options),
  // and the travel steps' planner over it.
  FrontierExplorer explorer_;
  TravelPlanner travel_;
  algos::Plan plan_;
  const MissionInput* input_ = nullptr;  // during tick() only
  MotionPort* motion_ = nullptr;         // during tick() only
  int plans_this_tick_ = 0;
  bool started_ = false;  // a usable input was seen
  const char* fault_reason_ = "";
  const char* termination_ = "";
  std::uint32_t next_plan_id_ = 1;
  std::uint32_t active_plan_id_ = 0;
  bool need_plan_ = true;
  std::uint64_t plan_snapshot_ = 0;  // sequence of the last planning failure (retry on a new one)
  double rotation_sign_ = 1.0;       // direction of the next in-place turn (+1 anticlockwise)
  int consecutive_failures_ = 0;     // motion failures in a row over all steps
  bool stop_sent_ = false;

 private:
  static void trace_hook(void* context, const TraceRecord& record);
  bool input_ok(const char*& why) const;
  // Posts kPlanEnded when the motion planner has ended the plan in flight.
  bool post_plan_end();

  Frame frame_;
  FixedVector<MissionTransition> log_;
  std::uint64_t log_dropped_ = 0;
  int grid_width_ = 0, grid_height_ = 0;
  double grid_resolution_m_ = 0.0;
  Point2 grid_origin_;
  hal::TimeNs last_now_ns_ = 0;
  int invalid_ticks_ = 0;
  int planning_slices_this_tick_ = 0;
};

}  // namespace sae::fsm
