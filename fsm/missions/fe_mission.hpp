#pragma once
// Frontier exploration as a mission: Discovery{Exploring} -> ReturnHome -> Done, or Failed with the
// reason. The FE baseline of the paper, and the FE half of SAE. Goals are re-evaluated at a fixed
// rate on the latest snapshot; only a real motion failure blacklists a goal (a goal replaced by a
// better one is preempted, not failed: m-explore-ros2 #51).
#include <cstddef>
#include <cstdint>

#include "fsm/missions/exploration_options.hpp"
#include "fsm/missions/mission_machine.hpp"
#include "fsm/planners/frontier_goal_loop.hpp"
#include "hal/support/settings_registry.hpp"

namespace sae::fsm {

// FE's own settings (fe.*); what it shares with SAE is ExplorationOptions (explore.*).
struct FeMissionOptions {
  // Discovery ends (returning home) after this; the run's duration caps it as well
  // (engine/exploration_mission.hpp), so the default leaves the cap to the run.
  double max_exploration_s = 1e6;
  // A narrow field of view sees little of its surroundings: discovery starts with a full turn in
  // place, and a turn is tried again before giving up on frontiers without a usable viewpoint.
  bool initial_look_around = true;
  std::int32_t look_arounds_before_giving_up = 1;

  Status validate() const;
  // fe.max_exploration_s, fe.initial_look_around, fe.look_arounds_before_giving_up.
  void declare_settings(SettingsScope scope);
};

// Plans sent and invalid input ticks are the StepStatistics (FE's goals: goal_statistics()).
struct FeStatistics : StepStatistics {
  std::uint64_t home_attempts = 0;
  std::uint64_t look_arounds = 0;
  double exploration_time_s = 0.0;  // start to the end of discovery
  double finished_time_s = 0.0;
};

class FeMission final : public MissionMachine {
 public:
  enum State : StateId {
    kDiscovery = 0,
    kLookAround,
    kExploring,
    kReturnHome,
    kDone,
    kFailed,
    kStateCount
  };

  FeMission();
  Status reserve(const ExplorationOptions& exploration, const FeMissionOptions& options,
                 const algos::OccupancyGrid& geometry);
  // With the shared options at their defaults.
  Status reserve(const FeMissionOptions& options, const algos::OccupancyGrid& geometry) {
    return reserve(ExplorationOptions{}, options, geometry);
  }

  const char* name() const override { return "fe"; }
  // FE's whole exploration is discovery: it has no refinement.
  algos::KeyframePhase keyframe_phase() const override { return algos::KeyframePhase::discovery; }
  std::uint64_t work_units() const override { return work_units_; }
  std::size_t bytes_required() const override;
  const char* signal_name(Signal signal) const override {
    return own_signal_name(signal, {"exploration_time_up"});
  }
  // Why discovery ended ("" while exploring).
  const char* exploration_end() const { return exploration_end_; }

  const FeStatistics& statistics() const { return statistics_; }
  const GoalLoopStatistics& goal_statistics() const { return goal_loop_.statistics(); }
  const FrontierExplorer& explorer() const { return explorer_; }
  bool has_goal() const { return goal_loop_.has_goal(); }
  const algos::Viewpoint& goal() const { return explorer_.goal(); }

 private:
  Reply discovery(const Event& e);
  Reply look_around(const Event& e);
  Reply exploring(const Event& e);
  Reply return_home(const Event& e);
  Reply done(const Event& e);
  Reply failed(const Event& e);

  enum Signals : Signal { kExplorationTimeUp = kFirstMissionSignal };

  StepStatistics& step_statistics() override { return statistics_; }
  void on_first_tick() override;
  bool post_mission_events() override;
  // FE's plans go out as planned: its paths start where the robot stands, and it keeps the
  // planner's path (no clear_path_start, unlike the SAE and navigation steps) and the plan's
  // turn fields as its look-around left them (the plan is part of the mission hash).
  void send_planned(std::uint32_t planner_id);
  void send_path(std::uint32_t planner_id, bool final_yaw, double yaw, double tolerance_m,
                 double yaw_tolerance);

  static const StateSpec kStates[kStateCount];
  ExplorationOptions exploration_;
  FeMissionOptions options_;
  FrontierGoalLoop goal_loop_;
  bool exploring_armed_ = false;  // exploring is active: its time limit is checked
  double start_s_ = -1.0;
  int look_arounds_ = 0;
  bool home_plan_needed_ = false;
  bool home_planning_ = false;  // a sliced plan home is under way
  bool sent_look_around_ = false;
  std::uint64_t home_snapshot_ = 0;
  const char* last_home_failure_ = "return home failed";
  const char* exploration_end_ = "";
  std::uint64_t work_units_ = 0;
  std::size_t bytes_ = 0;
  FeStatistics statistics_;
};

}  // namespace sae::fsm
