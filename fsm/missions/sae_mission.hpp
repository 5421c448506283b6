#pragma once
// The SAE mission (paper III, "System Design"): Discovery {LH-ALC, FE} -> ReturnHome ->
// Refinement {GGS} -> FinalReturn -> Done, with Paused (exact-leaf resume) and Fault/SafeStop.
// State chart, transition reasons and parameters: fsm/README.md ("SAE mission").
//
// One run-to-completion tick event per engine tick (a few more, up to max_steps_per_tick, when a
// step ends without sending a plan, so a new leaf acts in the same tick); at most one plan is
// sent per tick. Every transition is logged with its reason through the HSM trace hook into a
// fixed-capacity log. No allocation in tick() after reserve().
#include <cstddef>
#include <cstdint>

#include "algos/motion/plan.hpp"
#include "fsm/hsm/hsm.hpp"
#include "fsm/missions/exploration_options.hpp"
#include "fsm/missions/mission.hpp"
#include "fsm/missions/sae_options.hpp"
#include "fsm/planners/frontier_explorer.hpp"
#include "fsm/planners/frontier_goal_loop.hpp"
#include "fsm/planners/ggs_planner.hpp"
#include "fsm/planners/lh_alc_planner.hpp"
#include "fsm/planners/lighthouses.hpp"
#include "fsm/planners/travel_planner.hpp"

namespace sae::fsm {

// Planner ids carried by the plans (for logs): the FE mission uses 2 and 3 as well.
constexpr std::uint32_t kSaePlannerFrontier = 2;
constexpr std::uint32_t kSaePlannerHome = 3;
constexpr std::uint32_t kSaePlannerLighthouse = 4;
constexpr std::uint32_t kSaePlannerGgs = 5;
constexpr std::uint32_t kSaePlannerSafety = 6;

struct SaeTransition {
  hal::TimeNs time_ns = 0;
  Signal signal = kFirstUserSignal;
  StateId source = kTop;  // the state whose handler took the transition
  StateId from = kTop;    // innermost state before
  StateId to = kTop;      // innermost state after
  const char* reason = "";
};

struct SaePhaseStatistics {
  bool started = false;
  bool ended = false;
  std::uint64_t keyframes = 0;      // snapshot keyframes created during the phase
  std::uint64_t loop_closures = 0;  // increase of snapshot loop_closures during the phase
  double time_s = 0.0;              // pauses included
  // Baselines.
  std::uint64_t start_keyframes = 0;
  std::uint64_t start_loop_closures = 0;
  double start_s = 0.0;
};

struct SaeStatistics {
  // Steps (FE's goals are counted by the goal loop: SaeMission::goal_statistics()).
  std::uint64_t plans_sent = 0;
  std::uint64_t motion_failures = 0;
  std::uint64_t planning_failures = 0;  // no path / no reachable cell / path through an obstacle
  std::uint64_t steps_abandoned = 0;    // a travel or rotation given up after max_step_attempts
  // Returns home between the phases given up (the robot could not get there): the refinement
  // started from where the robot stood.
  std::uint64_t home_returns_abandoned = 0;
  std::uint64_t lighthouses_without_keyframes = 0;
  std::uint64_t ggs_legs = 0;
  std::uint64_t ggs_legs_skipped = 0;
  std::uint64_t invalid_input_ticks = 0;
  std::uint64_t paused_ticks = 0;
  // Phases (discovery = Discovery + ReturnHome, refinement = Refinement + FinalReturn).
  SaePhaseStatistics discovery;
  SaePhaseStatistics refinement;
  double exploration_time_without_ggs_s = -1.0;  // start -> home after discovery (-1: not yet)
  double exploration_time_with_ggs_s = -1.0;     // start -> Done
  std::uint64_t work_units = 0;
};

class SaeMission final : public Mission {
 public:
  enum State : StateId {
    kDiscovery = 0,
    kLhAlc,
    kHomeLighthouse,
    kNewLighthouse,
    kConnectTravel,
    kConnectRotate,
    kRevisitTravel,
    kRevisitRotate,
    kFe,
    kExploring,
    kReturnHome,
    kReturnHomeTravel,
    kReturnHomeRotate,
    kRefinement,
    kGgsClockwise,
    kGgsAnticlockwise,
    kFinalReturn,
    kFinalReturnTravel,
    kFinalReturnRotate,
    kDone,
    kPaused,
    kFault,
    kSafeStop,
    kStateCount
  };

  SaeMission();
  // Start-up: validates the options, reserves everything for snapshots of `geometry`'s grid.
  Status reserve(const ExplorationOptions& exploration, const SaeOptions& options,
                 const algos::OccupancyGrid& geometry);
  // With the shared options at their defaults.
  Status reserve(const SaeOptions& options, const algos::OccupancyGrid& geometry) {
    return reserve(ExplorationOptions{}, options, geometry);
  }

  const char* name() const override { return "sae"; }
  // Refinement from GGS's start to the end (final return included), as the phase statistics.
  algos::KeyframePhase keyframe_phase() const override {
    return statistics_.refinement.started ? algos::KeyframePhase::refinement
                                          : algos::KeyframePhase::discovery;
  }
  std::uint64_t work_units() const override { return statistics_.work_units; }
  std::size_t bytes_required() const override { return bytes_; }
  static std::size_t bytes_required(const ExplorationOptions& exploration,
                                    const SaeOptions& options,
                                    const algos::OccupancyGrid& geometry);
  void tick(const MissionInput& input, MotionPort& motion) override;
  MissionState state() const override;
  const char* termination() const override { return termination_; }

  // Commands, applied at the start of the next tick. Pause stops the robot (cancel) and saves
  // the leaf; resume returns to exactly that leaf, which re-issues its step's plan.
  void pause() { pending_pause_ = true; }
  void resume() { pending_resume_ = true; }

  const Hsm& machine() const { return machine_; }
  StateId current_state() const { return machine_.current_state(); }
  const char* state_name(StateId s) const { return machine_.name_of(s); }
  // The transition log, oldest first (the first transition_log_capacity transitions are kept).
  std::size_t transition_count() const { return log_.size(); }
  const SaeTransition& transition(std::size_t i) const { return log_[i]; }
  std::uint64_t transitions_dropped() const { return log_dropped_; }

  const LighthouseRegistry& lighthouses() const { return lighthouses_; }
  const LhAlcPlanner& lh_alc() const { return alc_; }
  const AlcStatistics& alc_statistics() const { return alc_.statistics(); }
  const GgsPlanner& ggs() const { return ggs_; }
  const FrontierExplorer& explorer() const { return explorer_; }
  const SaeStatistics& statistics() const { return statistics_; }
  const SaeOptions& options() const { return options_; }
  const char* fault_reason() const { return fault_reason_; }
  bool has_goal() const { return goal_loop_.has_goal(); }
  const GoalLoopStatistics& goal_statistics() const { return goal_loop_.statistics(); }

 private:
  enum class StepResult : std::uint8_t { running, done, abandoned };
  enum Signals : Signal { kTick = kFirstUserSignal, kPause, kResume, kFaultSignal };

  Reply discovery(const Event& e);
  Reply lh_alc_state(const Event& e);
  Reply home_lighthouse(const Event& e);
  Reply new_lighthouse(const Event& e);
  Reply connect_travel(const Event& e);
  Reply connect_rotate(const Event& e);
  Reply revisit_travel(const Event& e);
  Reply revisit_rotate(const Event& e);
  Reply lighthouse_travel(const Event& e, std::size_t lighthouse, const char* failed_reason,
                          StateId rotate_state, const char* arrived_reason);
  Reply lighthouse_rotate(const Event& e, VisitKind kind, std::size_t lighthouse,
                          const char* failed_reason, bool connect_when_done,
                          const char* done_reason);
  Reply fe(const Event& e);
  Reply exploring(const Event& e);
  Reply return_home(const Event& e);
  // `refine_on_failure`: a return home that cannot get there goes on to the refinement from
  // where the robot stands instead of faulting (the final return still faults).
  Reply home_travel(const Event& e, bool final_yaw, const char* failure, StateId rotate_state,
                    const char* reached_reason, bool refine_on_failure);
  Reply home_rotate(const Event& e, VisitKind visit, StateId next_state, const char* done_reason,
                    const char* failed_reason);
  Reply return_home_travel(const Event& e);
  Reply return_home_rotate(const Event& e);
  Reply refinement(const Event& e);
  Reply ggs_tour(const Event& e);
  Reply final_return(const Event& e);
  Reply final_return_travel(const Event& e);
  Reply final_return_rotate(const Event& e);
  Reply done(const Event& e);
  Reply paused(const Event& e);
  Reply fault(const Event& e);
  Reply safe_stop(const Event& e);

  // Pause and fault, shared by the four active top-level states.
  Reply active_common(const Event& e);
  Reply to_fault(const char* reason);
  void dispatch(const Event& e);
  static void trace_hook(void* context, const TraceRecord& record);

  // Steps.
  void begin_step();
  bool on_entry(const Event& e);  // true for entry; resets the step unless resuming
  StepResult drive_rotation(double rotation_rad);
  StepResult drive_travel(Point2 target, bool final_yaw, double yaw_rad, double tolerance_m,
                          std::uint32_t planner_id, int max_attempts);
  StepResult on_plan_failure(int max_attempts);
  bool plan_ended(algos::MotionOutcome& outcome);
  bool send_plan();
  bool path_clear();
  // One slice of the step's travel plan, at most one per tick (the mission's per-tick bound).
  TravelPlanner::Progress plan_travel_slice();
  TravelSlice travel_slice() const;
  bool take_planning_slice();
  void rotation_finished();
  bool rotation_snapshot_ready() const;
  Point2 home_position() const;
  std::int64_t newest_keyframe_id() const;
  void update_reference();
  void start_phase(SaePhaseStatistics& phase);
  void update_phase(SaePhaseStatistics& phase, bool end);
  bool input_ok(const char*& why) const;
  double now_s() const;

  static const StateSpec kStates[kStateCount];
  ExplorationOptions exploration_;
  SaeOptions options_;
  FrontierExplorer explorer_;
  GgsPlanner ggs_;
  LighthouseRegistry lighthouses_;
  LhAlcPlanner alc_;
  Hsm machine_;
  algos::Plan plan_;
  FixedVector<SaeTransition> log_;
  std::uint64_t log_dropped_ = 0;
  std::size_t bytes_ = 0;
  int grid_width_ = 0, grid_height_ = 0;
  double grid_resolution_m_ = 0.0;
  Point2 grid_origin_;

  // Tick context.
  const MissionInput* input_ = nullptr;
  MotionPort* motion_ = nullptr;
  int plans_this_tick_ = 0;
  int planning_slices_this_tick_ = 0;  // sliced planning work done in this tick (at most one)
  bool started_ = false;
  double start_s_ = 0.0;
  hal::TimeNs last_now_ns_ = 0;
  std::uint64_t last_sequence_ = 0;
  int invalid_ticks_ = 0;
  bool pending_pause_ = false;
  bool pending_resume_ = false;
  bool resuming_ = false;
  StateId saved_leaf_ = kTop;
  const char* fault_reason_ = "";
  const char* termination_ = "";
  int consecutive_failures_ = 0;

  // Current step.
  std::uint32_t next_plan_id_ = 1;
  std::uint32_t active_plan_id_ = 0;
  bool need_plan_ = true;
  double rotation_sign_ = 1.0;  // the direction of the next in-place turn (+1 anticlockwise)
  int step_failures_ = 0;
  std::uint64_t plan_snapshot_ = 0;  // sequence of the last planning failure (retry on a new one)
  bool rotation_done_ = false;
  hal::TimeNs rotation_end_ns_ = 0;
  std::int64_t keyframe_marker_ = -1;
  std::size_t connect_from_ = 0, connect_to_ = 0;
  std::size_t revisit_target_ = 0;
  VisitKind revisit_kind_ = VisitKind::alc_timer;
  bool reference_valid_ = false;
  std::uint32_t reference_id_ = 0;
  bool stop_sent_ = false;

  // FE.
  FrontierGoalLoop goal_loop_;

  TravelPlanner travel_;

  // GGS: the route is planned in slices (the costmap update, then the GGS planner's own).
  enum class RouteStage : std::uint8_t { costmap, ggs, planned };
  RouteStage route_stage_ = RouteStage::costmap;
  bool route_started_ = false;  // the current route stage was begun
  bool route_planned_ = false;
  std::size_t leg_ = 0;

  SaeStatistics statistics_;
};

}  // namespace sae::fsm
