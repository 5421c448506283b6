#pragma once
// The SAE mission (paper III, "System Design"): Discovery {LH-ALC, FE} -> ReturnHome ->
// Refinement {GGS} -> FinalReturn -> Done, with Paused (exact-leaf resume) and Fault/SafeStop.
// State chart, transition reasons and parameters: fsm/README.md ("SAE mission").
//
// Driven by events (mission_machine.hpp): kPlanEnded when a step's plan ends, kSnapshotNew for
// each new snapshot (Discovery moves the uncertainty reference), kDiscoveryTimeUp and
// kAlcTriggered while FE explores (exploring arms both on entry: an LH-ALC visit under way
// finishes before FE acts on them), kPause / kResume from the commands, and kTick, on which a step
// plans a slice or sends its plan. The active states sit in one composite, `active`, with deep
// history: a pause leaves it, a resume returns to exactly the leaf it left, whose entry keeps the
// step's progress (Hsm::entering_by_history). At most one plan is sent per tick. Every
// transition is logged with its reason into a fixed-capacity log. No allocation in tick() after
// reserve().
#include <cstddef>
#include <cstdint>

#include "fsm/missions/exploration_options.hpp"
#include "fsm/missions/mission_machine.hpp"
#include "fsm/missions/sae_options.hpp"
#include "fsm/planners/frontier_goal_loop.hpp"
#include "fsm/planners/ggs_planner.hpp"
#include "fsm/planners/lh_alc_planner.hpp"
#include "fsm/planners/lighthouses.hpp"

namespace sae::fsm {

// Planner ids carried by the plans (for logs): the FE mission uses 2 and 3 as well.
constexpr std::uint32_t kSaePlannerFrontier = 2;
constexpr std::uint32_t kSaePlannerHome = 3;
constexpr std::uint32_t kSaePlannerLighthouse = 4;
constexpr std::uint32_t kSaePlannerGgs = 5;
constexpr std::uint32_t kSaePlannerSafety = 6;

using SaeTransition = MissionTransition;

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

// Steps: plans sent, motion and planning failures, invalid input ticks (StepStatistics); FE's
// goals are counted by the goal loop (SaeMission::goal_statistics()).
struct SaeStatistics : StepStatistics {
  std::uint64_t steps_abandoned = 0;  // a travel or rotation given up after max_step_attempts
  // Returns home between the phases given up (the robot could not get there): the refinement
  // started from where the robot stood.
  std::uint64_t home_returns_abandoned = 0;
  std::uint64_t lighthouses_without_keyframes = 0;
  std::uint64_t ggs_legs = 0;
  std::uint64_t ggs_legs_skipped = 0;
  std::uint64_t paused_ticks = 0;
  // Phases (discovery = Discovery + ReturnHome, refinement = Refinement + FinalReturn).
  SaePhaseStatistics discovery;
  SaePhaseStatistics refinement;
  double exploration_time_without_ggs_s = -1.0;  // start -> home after discovery (-1: not yet)
  double exploration_time_with_ggs_s = -1.0;     // start -> Done
  std::uint64_t work_units = 0;
};

class SaeMission final : public MissionMachine {
 public:
  enum State : StateId {
    kActive = 0,
    kDiscovery,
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

  // Commands, applied at the start of the next tick. Pause stops the robot (cancel) and leaves
  // `active`; resume returns to exactly the leaf it left, which re-issues its step's plan.
  void pause() { pending_pause_ = true; }
  void resume() { pending_resume_ = true; }
  const char* signal_name(Signal signal) const override;

  const LighthouseRegistry& lighthouses() const { return lighthouses_; }
  const LhAlcPlanner& lh_alc() const { return alc_; }
  const AlcStatistics& alc_statistics() const { return alc_.statistics(); }
  const GgsPlanner& ggs() const { return ggs_; }
  const FrontierExplorer& explorer() const { return explorer_; }
  const SaeStatistics& statistics() const { return statistics_; }
  const SaeOptions& options() const { return options_; }
  bool has_goal() const { return goal_loop_.has_goal(); }
  const GoalLoopStatistics& goal_statistics() const { return goal_loop_.statistics(); }

 private:
  enum class StepResult : std::uint8_t { running, done, abandoned };
  // What a step made of an event: not one of its signals, a plan end it retries on the next
  // kTick (no check yet, as a retry may still be sent this tick), or a result to act on.
  enum class StepEvent : std::uint8_t { other, retrying, result };
  // In signal_name's order.
  enum Signals : Signal {
    kPause = kFirstMissionSignal,
    kResume,
    kSnapshotNew,
    kDiscoveryTimeUp,
    kAlcTriggered,  // payload: the AlcDecision
  };

  Reply active(const Event& e);
  Reply discovery(const Event& e);
  Reply home_lighthouse(const Event& e);
  Reply new_lighthouse(const Event& e);
  Reply connect_travel(const Event& e);
  Reply connect_rotate(const Event& e);
  Reply revisit_travel(const Event& e);
  Reply revisit_rotate(const Event& e);
  Reply lighthouse_travel(const Event& e, std::size_t lighthouse, const char* failed_reason,
                          StateId rotate_state, const char* arrived_reason);
  Reply lighthouse_rotate(const Event& e, VisitKind kind, std::size_t lighthouse,
                          StateId next_state, const char* done_reason, const char* failed_reason,
                          bool connect_when_done);
  Reply exploring(const Event& e);
  Reply explore_plan_ended(algos::MotionOutcome outcome);
  Reply explore_tick();
  Reply alc_triggered(const AlcDecision& decision);
  // `refine_on_failure`: a return home that cannot get there goes on to the refinement from
  // where the robot stands instead of faulting (the final return still faults).
  Reply home_travel(const Event& e, bool final_yaw, const char* failure, StateId rotate_state,
                    const char* reached_reason, bool refine_on_failure);
  Reply return_home_travel(const Event& e);
  Reply return_home_rotate(const Event& e);
  Reply refinement(const Event& e);
  Reply ggs_tour(const Event& e);
  Reply ggs_plan_route();
  Reply ggs_leg_finished(StepResult result, bool clockwise);
  Reply ggs_tour_done(bool clockwise);
  Reply final_return_travel(const Event& e);
  Reply final_return_rotate(const Event& e);
  Reply done(const Event& e);
  Reply paused(const Event& e);
  Reply fault(const Event& e);
  Reply safe_stop(const Event& e);
  Reply to_fault(const char* reason);

  // The tick (mission_machine.hpp).
  StepStatistics& step_statistics() override { return statistics_; }
  void on_first_tick() override;
  void before_steps() override;
  bool post_mission_events() override;
  void after_steps() override;

  // Steps.
  void begin_step();
  bool on_entry(const Event& e);  // true for entry; resets the step unless entered by history
  StepEvent rotation_event(const Event& e, double rotation_rad, StepResult& result);
  StepEvent travel_event(const Event& e, Point2 target, bool final_yaw, double yaw_rad,
                         double tolerance_m, std::uint32_t planner_id, int max_attempts,
                         StepResult& result);
  // True when the handler answers `answer` now (not the step's signal, or a retry).
  static bool step_answers(StepEvent step_event, Reply& answer);
  StepResult rotation_plan_ended(algos::MotionOutcome outcome);
  StepResult travel_plan_ended(algos::MotionOutcome outcome, int max_attempts);
  StepResult travel_tick(Point2 target, bool final_yaw, double yaw_rad, double tolerance_m,
                         std::uint32_t planner_id, int max_attempts);
  StepResult on_plan_failure(int max_attempts);
  bool stuck() const { return consecutive_failures_ >= options_.max_consecutive_motion_failures; }
  // One slice of the step's travel plan to `target`, at most one per tick (the mission's per-tick
  // bound); `found` with a path from where the robot has got to.
  TravelPlanner::Progress plan_travel_slice(Point2 target);
  TravelSlice travel_slice() const;
  void rotation_finished();
  bool rotation_snapshot_ready() const;
  Point2 home_position() const;
  std::int64_t newest_keyframe_id() const;
  void update_reference();
  void start_phase(SaePhaseStatistics& phase);
  void update_phase(SaePhaseStatistics& phase, bool end);

  static const StateSpec kStates[kStateCount];
  ExplorationOptions exploration_;
  SaeOptions options_;
  GgsPlanner ggs_;
  LighthouseRegistry lighthouses_;
  LhAlcPlanner alc_;
  std::size_t bytes_ = 0;

  double start_s_ = 0.0;
  std::uint64_t last_sequence_ = 0;
  bool pending_pause_ = false;
  bool pending_resume_ = false;
  bool exploring_armed_ = false;  // exploring is active: its time limit and LH-ALC are checked

  // Current step.
  int step_failures_ = 0;
  bool rotation_done_ = false;
  hal::TimeNs rotation_end_ns_ = 0;
  std::int64_t keyframe_marker_ = -1;
  std::size_t connect_from_ = 0, connect_to_ = 0;
  std::size_t revisit_target_ = 0;
  VisitKind revisit_kind_ = VisitKind::alc_timer;
  bool reference_valid_ = false;
  std::uint32_t reference_id_ = 0;

  // FE.
  FrontierGoalLoop goal_loop_;

  // GGS: the route is planned in slices (the costmap update, then the GGS planner's own).
  enum class RouteStage : std::uint8_t { costmap, ggs, planned };
  RouteStage route_stage_ = RouteStage::costmap;
  bool route_started_ = false;  // the current route stage was begun
  bool route_planned_ = false;
  std::size_t leg_ = 0;

  SaeStatistics statistics_;
};

}  // namespace sae::fsm
