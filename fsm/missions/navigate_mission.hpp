#pragma once
// Navigation on a saved map (issue 15; the paper's relocalisation route, Fig. 7): the robot starts
// at home in the saved map's frame and drives through a fixed list of goals with the engine's own
// planners (the explorer's sliced A* on the snapshot grid, which starts as the saved map's grid and
// takes live depth), then returns home. Localisation is the engine's business (every keyframe is
// relocalised against the saved map and corrects the pose the mission receives); the mission only
// drives.
//
// State chart (hsm.hpp):
//   navigation ─┬─ to_goal      travel to goal i, turning to its heading at the end (the turn
//               │               makes keyframes there, so the relocaliser sees the goal)
//               ├─ settle       stand settle_s at the goal (or home) for the relocalisations of
//               │               the last keyframes; a corrected pose off the goal by more than
//               │               reapproach_margin_m beyond the tolerance approaches again
//               ├─ recover      a full in-place turn after a failed leg (new views for the
//               │               relocaliser, a way out of a tight spot), then the leg again
//               └─ return_home  travel home, final heading 0, then settle
//   done          fault ─ safe_stop
//
// Transitions (from -> to: reason, exact text in the log):
//   (start) -> to_goal: `start`
//   to_goal -> settle: `at the goal: settle`
//   to_goal -> recover: `leg failed: recovery turn`
//   to_goal -> to_goal / return_home: `goal abandoned: next goal` /
//       `last goal abandoned: return home` / `no goals: return home`
//   settle -> to_goal: `settled at the goal: next goal`
//   settle -> return_home: `settled at the last goal: return home`
//   settle -> to_goal / return_home: `relocalised off the goal: approach again`
//   settle -> done: `home reached`
//   recover -> to_goal / return_home: `recovery turn done: retry the leg` /
//       `recovery turn failed: retry the leg`
//   return_home -> settle / recover / safe_stop: `at home: settle` /
//       `return home failed: recovery turn` / `return home failed`
//   navigation -> safe_stop: `repeated motion failures`, `invalid input: ...`
//
// A leg is a travel step: planned in slices (one per tick), the plan sent from where the robot has
// got to; `reached` ends it, a failure (blocked, timeout, no progress, rejected, or no path on a
// new snapshot) is retried after a recovery turn up to `max_leg_attempts` times, then the goal is
// abandoned (counted) and the next one taken; `preempted`/`cancelled` by someone else re-plans.
// Driven by events (mission_machine.hpp): kPlanEnded when a leg's or a turn's plan ends, kTick
// for the planning slices, the settling time and the plans to send.
// No heap after reserve() (tests/alloc/alloc_navigate_mission.cpp).
#include <cstddef>
#include <cstdint>

#include "fsm/missions/mission_machine.hpp"
#include "fsm/planners/ggs_planner.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/status.hpp"

namespace sae::fsm {

constexpr std::uint32_t kNavigatePlannerGoal = 7;
constexpr std::uint32_t kNavigatePlannerHome = 8;
constexpr std::uint32_t kNavigatePlannerRecovery = 9;

struct NavigateOptions {
  FrontierExplorerOptions explorer;  // costmap and A* (the same planner the explorations use)
  std::size_t search_expansions_per_tick = 15000;  // A* cells per tick (sliced planning)
  std::size_t max_goals = 1024;                    // goals given with set_goals()
  // Goals are judged by the tool within 0.3 m of the truth; the planner stops within this of
  // the believed goal, leaving the rest of the 0.3 m to the localisation error.
  double goal_tolerance_m = 0.15;
  double home_tolerance_m = 0.15;
  double home_yaw_tolerance_rad = 0.20;
  // A goal in a lethal or unreachable cell of the costmap snaps to the nearest reachable one
  // within this (the goals keep clearance in the true world; the saved map's walls may be a few
  // cells off).
  double snap_radius_m = 0.6;
  // Standing at a goal: the last keyframes' relocalisations arrive within ~1.5 s (a lost query's
  // sweep); a correction that leaves the robot more than the margin beyond the tolerance off the
  // goal sends it back, at most max_reapproaches times a goal.
  double settle_s = 2.0;
  double reapproach_margin_m = 0.10;
  int max_reapproaches = 2;
  int max_leg_attempts = 3;  // failed plans of one leg before the goal is abandoned
  int max_home_attempts = 8;
  int max_consecutive_motion_failures = 12;  // in a row over all legs: the robot is stuck
  int max_consecutive_invalid_inputs = 5;
  double recovery_rotation_rad = 2.0 * kPi;  // the recovery turn (one full turn)
  double rotation_rate_rad_s = 0.5;          // as the lighthouse turns: tracking survives
  int max_steps_per_tick = 3;                // transitions chained in one tick until a plan is sent
  std::size_t transition_log_capacity = 512;

  Status validate() const;
};

enum class GoalOutcome : std::uint8_t { reached, abandoned };

struct NavigateGoalRecord {
  std::uint32_t goal = 0;  // index into the goals
  GoalOutcome outcome = GoalOutcome::reached;
  hal::TimeNs time_ns = 0;  // when the leg ended
  std::uint32_t attempts = 0;
};

using NavigateTransition = MissionTransition;

// Plans sent, motion and planning failures and invalid input ticks are the StepStatistics.
struct NavigateStatistics : StepStatistics {
  std::uint64_t goals_reached = 0;
  std::uint64_t goals_abandoned = 0;
  std::uint64_t recoveries = 0;
  std::uint64_t reapproaches = 0;    // goals approached again after a correction at the goal
  std::uint64_t recovery_ticks = 0;  // ticks spent in recover
  std::uint64_t work_units = 0;
  bool home_reached = false;
};

class NavigateMission final : public MissionMachine {
 public:
  enum State : StateId {
    kNavigation,
    kToGoal,
    kSettle,
    kRecover,
    kReturnHome,
    kDone,
    kFault,
    kSafeStop,
    kStateCount
  };

  NavigateMission();
  Status reserve(const NavigateOptions& options, const algos::OccupancyGrid& geometry);
  static std::size_t bytes_required(const NavigateOptions& options,
                                    const algos::OccupancyGrid& geometry);
  // Start-up, after reserve() and before the first tick: the goals in the map frame (home is the
  // map origin, where the run starts), in the order they are driven; each is reached at its yaw.
  Status set_goals(const Pose2* goals, std::size_t count);

  const char* name() const override { return "navigate"; }
  std::size_t bytes_required() const override { return bytes_; }
  std::uint64_t work_units() const override { return statistics_.work_units; }

  std::size_t goal_count() const { return goals_.size(); }
  std::size_t current_goal() const { return goal_; }
  const FixedVector<NavigateGoalRecord>& goal_records() const { return records_; }
  const NavigateStatistics& statistics() const { return statistics_; }
  const FrontierExplorer& explorer() const { return explorer_; }

 private:
  enum class StepResult : std::uint8_t { running, done, failed };

  Reply navigation(const Event& e);
  Reply to_goal(const Event& e);
  Reply settle(const Event& e);
  Reply recover(const Event& e);
  Reply return_home(const Event& e);
  Reply done(const Event& e);
  Reply fault(const Event& e);
  Reply safe_stop(const Event& e);

  StepStatistics& step_statistics() override { return statistics_; }
  void before_steps() override;
  void begin_step();
  // A leg's entry (a new step) and exit (its sliced plan dropped); true for those two signals.
  bool leg_boundary(const Event& e);
  // A leg's or a turn's events: kPlanEnded and kTick (`handled` false for the others).
  StepResult travel_event(const Event& e, Point2 target, double yaw_rad, double tolerance_m,
                          std::uint32_t planner_id, bool& handled);
  StepResult rotation_event(const Event& e, bool& handled);
  StepResult travel_tick(Point2 target, double yaw_rad, double tolerance_m,
                         std::uint32_t planner_id);
  StepResult step_plan_ended(algos::MotionOutcome outcome, bool rotation);
  // After a failed leg or goal: the next goal, or home after the last.
  Reply next_goal(const char* next_reason, const char* home_reason);

  static const StateSpec kStates[kStateCount];
  NavigateOptions options_;
  ReachableCells reachable_;
  FixedVector<Pose2> goals_;
  FixedVector<NavigateGoalRecord> records_;
  std::size_t bytes_ = 0;

  std::size_t goal_ = 0;
  int leg_failures_ = 0;  // failed plans of the current leg (survives the recovery turn)
  int reapproaches_ = 0;  // of the current goal
  hal::TimeNs settle_start_ns_ = 0;
  NavigateStatistics statistics_;
};

}  // namespace sae::fsm
