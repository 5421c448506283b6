#pragma once
// Frontier exploration as a mission: Discovery{Exploring} -> ReturnHome -> Done, or Failed with the
// reason. The FE baseline of the paper, and the FE half of SAE. Goals are re-evaluated at a fixed
// rate on the latest snapshot; only a real motion failure blacklists a goal (a goal replaced by a
// better one is preempted, not failed: m-explore-ros2 #51).
#include <cstddef>
#include <cstdint>

#include "fsm/hsm/hsm.hpp"
#include "fsm/missions/exploration_options.hpp"
#include "fsm/missions/mission.hpp"
#include "fsm/planners/frontier_explorer.hpp"
#include "fsm/planners/frontier_goal_loop.hpp"
#include "hal/core/settings_registry.hpp"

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

struct FeStatistics {
  std::uint64_t home_attempts = 0;
  std::uint64_t look_arounds = 0;
  double exploration_time_s = 0.0;  // start to the end of discovery
  double finished_time_s = 0.0;
};

class FeMission final : public Mission {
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
  void tick(const MissionInput& input, MotionPort& motion) override;
  MissionState state() const override;
  const char* termination() const override { return termination_; }
  // Why discovery ended ("" while exploring).
  const char* exploration_end() const { return exploration_end_; }

  const FeStatistics& statistics() const { return statistics_; }
  const GoalLoopStatistics& goal_statistics() const { return goal_loop_.statistics(); }
  const FrontierExplorer& explorer() const { return explorer_; }
  const Hsm& machine() const { return machine_; }
  bool has_goal() const { return goal_loop_.has_goal(); }
  const algos::Viewpoint& goal() const { return explorer_.goal(); }

 private:
  Reply discovery(const Event& e);
  Reply look_around(const Event& e);
  Reply exploring(const Event& e);
  Reply return_home(const Event& e);
  Reply done(const Event& e);
  Reply failed(const Event& e);

  void send_path(std::uint32_t planner_id, bool final_yaw, double yaw, double tolerance_m,
                 double yaw_tolerance);
  bool plan_ended(algos::MotionOutcome& outcome) const;

  static const StateSpec kStates[kStateCount];
  ExplorationOptions exploration_;
  FeMissionOptions options_;
  FrontierExplorer explorer_;
  Hsm machine_;
  algos::Plan plan_;
  const MissionInput* input_ = nullptr;
  MotionPort* motion_ = nullptr;
  std::uint32_t next_plan_id_ = 1;
  std::uint32_t active_plan_id_ = 0;
  std::uint32_t handled_plan_id_ = 0;
  FrontierGoalLoop goal_loop_;
  double start_s_ = -1.0;
  int look_arounds_ = 0;
  bool home_plan_needed_ = false;
  bool home_planning_ = false;  // a sliced plan home is under way
  bool sent_look_around_ = false;
  std::uint64_t home_snapshot_ = 0;
  const char* last_home_failure_ = "return home failed";
  const char* termination_ = "";
  const char* exploration_end_ = "";
  std::uint64_t work_units_ = 0;
  std::size_t bytes_ = 0;
  FeStatistics statistics_;
};

}  // namespace sae::fsm
