#pragma once
// The motion planner: turns the active Plan into exactly one velocity command per control tick.
// Path following is a dynamic-window local planner: (v, w) targets sampled inside the speed
// limits and what the acceleration limits reach within window_s, each rolled out over a short
// horizon (ramping toward the target at the acceleration limit, then constant), and scored
// against clearance to live-scan endpoints and occupied snapshot cells, progress toward a carrot
// on the path, path distance, heading and speed. The command is the first ramp step, so the
// per-tick acceleration limits hold by construction. In-place primitives turn at a slow
// configured rate so that visual tracking survives the spin. Progress monitoring counts rotation
// as progress (field notes item 6), so a long spin is never aborted as "no progress". A collision
// guard on the raw scan endpoints caps forward speed to what can stop before contact.
//
// Deterministic and allocation-free after reserve(): fixed arrays only, candidates in a fixed
// order (linear target ascending, then angular ascending; the first best wins), time only from
// the input stamp. See algos/motion/README.md.
#include <cstddef>
#include <cstdint>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/mapping/scan.hpp"
#include "algos/motion/local_clearance_field.hpp"
#include "algos/motion/plan.hpp"
#include "hal/base_drive.hpp"
#include "hal/clock.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct MotionOptions {
  // Capacities.
  std::size_t path_capacity = 4096;  // waypoints a plan may hold
  std::size_t max_scan_beams = 640;  // beams per live scan (one per depth-image column)

  double control_period_s = 0.1;  // nominal tick; caps the dt of the acceleration window

  // Speed caps of the planner itself; the command also stays inside hal::BaseLimits.
  double max_linear_m_s = 0.30;
  double max_angular_rad_s = 0.80;
  // In-place turns (rotate plans, turning toward the path, the final yaw). Slow enough for visual
  // tracking: heading drift was reported at ~1.5 rad/s (field notes), iRotate spins at 0.6 rad/s.
  double rotation_rate_rad_s = 0.50;

  // Dynamic window.
  double horizon_s = 1.5;  // length of each candidate rollout
  // Targets are sampled over the speeds reachable within this time (acceleration * window_s);
  // each rollout ramps toward its target at the acceleration limit.
  double window_s = 1.0;
  double sim_step_s = 0.1;   // sample spacing along a rollout
  int linear_samples = 7;    // speeds sampled across the window (inclusive ends)
  int angular_samples = 15;  // turn rates sampled across the window (odd: keeps w = 0 centred)

  // Footprint: a disc. hal::BaseLimits::footprint_radius_m overrides this when it is > 0.
  double footprint_radius_m = 0.17;
  double safety_margin_m = 0.05;  // arcs must keep radius + margin from obstacles
  double stop_margin_m = 0.03;    // the collision guard keeps radius + this from scan endpoints
  double clearance_cap_m = 0.30;  // clearance beyond radius + this earns no more score
  // Unobserved space: rollouts (and the backoff) never move the footprint disc, grown by this
  // margin, into a snapshot cell that is not free (unknown or only half cleared) unless the
  // live scan clears it this tick. The narrow depth field of view leaves the space beside the
  // robot unseen, so an arc can otherwise brush an obstacle nobody has looked at. Such space
  // stops a rollout like an obstacle does (the robot may drive up to it while it can stop, and
  // looking ahead clears it); cells under the current footprint are exempt (the robot stands on
  // them). Negative: unobserved space is ignored. On (0: the bare footprint) since the map no
  // longer erases obstacles seen nearer than the sensor's minimum range, which had left wrongly
  // free cells for it to get pinned on.
  double unobserved_margin_m = 0.0;

  // Path following.
  double lookahead_m = 0.60;         // carrot distance ahead of the projection on the path
  double projection_search_m = 1.0;  // how far ahead the projection may jump per tick
  // An obstructed carrot moves sideways (path normal) up to detour_max_m to pass the obstacle,
  // else up to carrot_search_m along the path to the first free point behind it.
  double detour_max_m = 1.0;
  double carrot_search_m = 1.5;
  // Heading error to the carrot that starts an in-place turn (60 deg) ...
  double rotate_in_place_enter_rad = 1.05;
  double rotate_in_place_exit_rad = 0.35;  // ... and ends it (20 deg): hysteresis
  double slowdown_distance_m = 0.60;       // speed cap falls linearly over this distance to goal
  double min_approach_speed_m_s = 0.05;    // ... but never below this while approaching

  // Candidate cost (lower is better). Units: per metre, per radian, per unit fraction.
  double weight_carrot_m = 1.0;         // distance from arc end to the carrot
  double weight_path_m = 0.6;           // distance from arc end to the path
  double weight_heading_rad = 0.15;     // heading error at arc end toward the carrot
  double weight_clearance = 0.20;       // 1 when touching radius + margin, 0 at clearance cap
  double weight_speed = 0.30;           // reward for v / max speed
  double weight_obstacle_ahead = 0.40;  // fraction of the horizon lost to an obstacle ahead

  // Blocked handling.
  double blocked_speed_m_s = 0.02;          // a target slower than this is not motion
  int blocked_ticks_before_recovery = 10;   // consecutive blocked ticks before a recovery step
  double recovery_rotation_rad = 0.5;       // recovery 1: turn left in place by this much
  double backoff_distance_m = 0.15;         // recovery 2: reverse straight by this much ...
  double backoff_speed_m_s = 0.05;          // ... at this speed, if the map shows room behind
  double recovery_reset_distance_m = 0.30;  // along-path progress that re-arms the recoveries

  // Progress: a plan fails as no-progress when neither the remaining distance nor the
  // accumulated rotation advanced by its threshold within the window.
  double progress_window_s = 15.0;
  double progress_distance_m = 0.10;
  double progress_rotation_rad = 0.30;

  // Automatic timeout: base + path_length / speed + factor * rotation / rate.
  double timeout_base_s = 20.0;
  double timeout_speed_m_s = 0.10;
  double timeout_rotation_factor = 2.0;

  // Local clearance field (centred on the robot, map-frame aligned).
  double local_window_m = 4.0;
  double local_resolution_m = 0.05;

  // Standstill (stop plans) and estimator corrections.
  double stopped_linear_m_s = 0.01;
  double stopped_angular_rad_s = 0.02;
  // A per-tick yaw change beyond this is an estimator correction (loop closure), not rotation:
  // the measured angular rate * dt is integrated instead.
  double yaw_jump_rad = 0.30;

  Status validate() const;
  // Its keys, under the scope its owner gives (hal/support/settings_registry.hpp).
  void declare_settings(SettingsScope scope);
};

// The input of one control tick.
struct MotionInput {
  hal::TimeNs now_ns = 0;                  // HAL clock
  Pose2 pose;                              // base pose estimate, map frame
  hal::VelocityCommand measured_velocity;  // current measured base velocity
  hal::BaseLimits limits;                  // the base's limits (must be finite, > 0)
  // Latest live scan (ranges in metres per beam, 0 = no return) and its geometry; nullptr = none.
  const float* ranges_m = nullptr;
  const ScanGeometry* scan_geometry = nullptr;
  // Base pose (map frame) at which the scan was taken; nullptr = `pose`.
  const Pose2* scan_pose = nullptr;
  // Latest world-snapshot grid, read through state(); nullptr = none.
  const OccupancyGrid* grid = nullptr;
};

// How the current (most recent) plan stands. Each value is distinct on purpose: the explorer
// treats a preempted or cancelled plan differently from a failed one.
enum class MotionOutcome : std::uint8_t {
  idle = 0,                // no plan was ever set
  active = 1,              // being executed
  reached = 2,             // goal / yaw / rotation / standstill reached within tolerance
  failed_blocked = 3,      // no admissible forward arc, recoveries exhausted
  failed_timeout = 4,      // plan time budget used up
  failed_no_progress = 5,  // neither distance nor rotation advanced within the window
  preempted = 6,           // replaced by set_plan() while active
  cancelled = 7,           // cancel() while active
  rejected = 8,            // set_plan() with an invalid plan; never started
};

enum class MotionFailure : std::uint8_t {
  none = 0,
  no_admissible_trajectory = 1,  // failed_blocked
  timeout = 2,                   // failed_timeout
  no_progress = 3,               // failed_no_progress
  empty_path = 4,                // rejected: follow_path without waypoints
  path_capacity_exceeded = 5,    // rejected: more waypoints than MotionOptions::path_capacity
  invalid_plan_value = 6,        // rejected: NaN/inf waypoint or one beyond 1e6 m, negative
                                 // tolerance, missing yaw...
  not_reserved = 7,              // rejected: set_plan() before a successful reserve()
};

// What the planner is doing this tick (for logs and tests). A mode computed afresh each tick from
// the plan and the robot's situation, not a state machine: the planner is in algos/, below fsm/'s
// HSM (rule 5), and its modes have no entry or exit actions; what persists between ticks (the
// recovery's phase, the progress watch) is explicit state of the plan lifecycle.
enum class MotionMode : std::uint8_t {
  idle = 0,               // no active plan: braking to / holding standstill
  following = 1,          // dynamic window along the path
  turning_to_path = 2,    // in-place turn toward the carrot (heading error too large)
  final_rotation = 3,     // in-place turn to the goal yaw
  rotating = 4,           // rotate_to_yaw / rotate_full_turn
  stopping = 5,           // stop plan
  recovery_rotation = 6,  // blocked: short in-place turn
  recovery_backoff = 7,   // blocked: reversing
};

const char* to_string(MotionOutcome outcome);
const char* to_string(MotionFailure failure);
const char* to_string(MotionMode mode);

struct PlanRecord {
  std::uint32_t plan_id = 0;
  std::uint32_t planner_id = 0;
  PlanKind kind = PlanKind::stop;
  MotionOutcome outcome = MotionOutcome::idle;
  MotionFailure failure = MotionFailure::none;
  hal::TimeNs ended_ns = 0;  // stamp of the last update() before it ended
};

// How far the current plan has come: each plan starts from these zeros (MotionPlanner::set_plan).
struct PlanProgress {
  double elapsed_s = 0.0;
  double remaining_m = 0.0;               // along the path to the goal (follow_path)
  double yaw_error_rad = 0.0;             // to the goal yaw / remaining turn (rotation phases)
  double accumulated_rotation_rad = 0.0;  // signed, since the plan started
  double absolute_rotation_rad = 0.0;     // sum of |yaw change|, since the plan started
  int blocked_ticks = 0;
  int recovery_stage = 0;                 // 0 none used, 1 turned, 2 backed off
  std::size_t admissible_candidates = 0;  // last dynamic-window tick
  std::size_t forward_candidates = 0;     // admissible with v >= blocked_speed_m_s
};

struct MotionStatus : PlanProgress {
  // The current (most recent) plan, beside its progress.
  MotionOutcome outcome = MotionOutcome::idle;
  MotionFailure failure = MotionFailure::none;
  MotionMode mode = MotionMode::idle;
  PlanKind kind = PlanKind::stop;
  std::uint32_t plan_id = 0;
  std::uint32_t planner_id = 0;
  double timeout_s = 0.0;
  std::size_t unobserved_stops = 0;  // rollouts stopped by unobserved space, last tick
  // Counters since reserve().
  std::uint64_t ticks = 0;
  std::uint64_t emergency_stops = 0;      // collision guard cut speed faster than the decel limit
  std::uint64_t invalid_input_ticks = 0;  // NaN pose/velocity, bad limits, too many beams
  std::uint64_t plans_ended = 0;
  // Work done (cells of the local field, rollout steps): the engine's tick accounting.
  std::uint64_t work_units = 0;
  // The last plan that ended (reached, failed, preempted, cancelled or rejected).
  PlanRecord previous;
};

class MotionPlanner {
 public:
  static std::size_t bytes_required(const MotionOptions& options);
  // Start-up: validates the options and reserves every buffer. Resets to idle.
  Status reserve(const MotionOptions& options);
  // The most work units one update() counts once reserved: the local clearance field's window
  // (cleared, swept twice, filled) and the dynamic window's rollouts. The engine checks its motion
  // stage budget against it at start-up.
  std::uint64_t max_work_units_per_update() const;

  // Starts `plan` (copied, no allocation). An active plan ends as `preempted`. An invalid plan
  // ends at once as `rejected` with the reason in status().failure.
  void set_plan(const Plan& plan);
  // Ends the active plan as `cancelled`; the next ticks brake to standstill.
  void cancel();
  // The base was held still by someone else for `held_ns` without update() being called (the
  // engine's zero-velocity hold): the active plan's timeout and progress window move on by as
  // much, so the hold is not counted against it.
  void hold_clock(hal::TimeNs held_ns);
  // One control tick: exactly one command, inside the speed limits and (except for a collision
  // guard stop, counted in status().emergency_stops) the acceleration limits.
  hal::VelocityCommand update(const MotionInput& input);

  const MotionStatus& status() const { return status_; }
  const Plan& plan() const { return plan_; }
  const MotionOptions& options() const { return options_; }

  // Clearance (m) from a map-frame point to the nearest obstacle of the last tick's local field
  // (scan endpoints and occupied cells); local_window_m / 2 when none is near. For tests and logs.
  double clearance_at(Point2 point) const;
  // Distance (m) from a map-frame point to the nearest unobserved cell (as a square) of the last
  // tick's field; local_window_m / 2 when none is near. For tests and logs.
  double unobserved_clearance_at(Point2 point) const;

 private:
  struct Window {
    double linear_lo = 0.0, linear_hi = 0.0, angular_lo = 0.0, angular_hi = 0.0;
  };

  void end_plan(MotionOutcome outcome, MotionFailure failure);
  MotionFailure check_plan(const Plan& plan) const;
  void start_plan_clock(const MotionInput& input);
  void track_rotation(const MotionInput& input, double dt_s);
  void build_local_field(const MotionInput& input);
  bool footprint_unobserved(Point2 centre) const;
  void update_path_projection(Point2 position);
  Point2 point_at_arc_length(double s_m) const;
  double distance_to_path_near(Point2 point, double s_until_m) const;
  bool check_progress();
  hal::VelocityCommand brake(const MotionInput& input) const;
  hal::VelocityCommand turn_in_place(const MotionInput& input, double error_rad,
                                     double rate_rad_s) const;
  hal::VelocityCommand follow_path(const MotionInput& input);
  hal::VelocityCommand dynamic_window(const MotionInput& input, Point2 carrot, double speed_cap,
                                      bool path_obstructed);
  bool reverse_is_clear(const Pose2& pose) const;
  Point2 detour_carrot(Point2 position, Point2 carrot, double carrot_s, double total_m,
                       double inflated_m) const;
  hal::VelocityCommand guard(const MotionInput& input, hal::VelocityCommand command);
  double plan_rate_rad_s() const;

  MotionOptions options_;
  bool reserved_ = false;
  Plan plan_;
  FixedVector<double> cumulative_m_;  // arc length at each waypoint
  MotionStatus status_;

  // Per-tick context: the base's limits with the speeds capped by the options, and the options'
  // footprint where the base gives none.
  hal::BaseLimits limits_;
  double dt_window_s_ = 0.0;
  double best_target_linear_m_s_ = 0.0;  // target speed of the last dynamic-window choice

  // Plan progress state.
  bool plan_started_ = false;
  hal::TimeNs plan_start_ns_ = 0;
  hal::TimeNs last_time_ns_ = 0;
  bool have_last_time_ = false;
  bool have_last_yaw_ = false;
  double last_yaw_rad_ = 0.0;
  std::size_t segment_index_ = 0;
  double projection_s_m_ = 0.0;
  bool position_reached_ = false;
  bool turning_ = false;
  hal::TimeNs progress_window_start_ns_ = 0;
  double progress_best_remaining_m_ = 0.0;
  double progress_rotation_at_start_rad_ = 0.0;
  double best_remaining_m_ = 0.0;
  // Recovery state.
  double recovery_start_rotation_rad_ = 0.0;
  Pose2 backoff_start_;
  double recovery_progress_s_m_ = 0.0;

  // Rebuilt every tick around the robot (build_local_field).
  LocalClearanceField field_;
};

}  // namespace sae::algos
