#pragma once
// What the engine runs: a mission reads the world snapshot and the motion planner's status each
// tick and sends plans through the one motion port. The SAE machine, the FE machine and the
// scripted route are missions.
#include <cstddef>
#include <cstdint>

#include "algos/mapping/keyframe_store.hpp"
#include "algos/motion/motion_planner.hpp"
#include "algos/motion/plan.hpp"
#include "fsm/planners/world_snapshot.hpp"
#include "hal/clock.hpp"
#include "hal/support/pose2.hpp"

namespace sae::fsm {

struct MissionInput {
  hal::TimeNs now_ns = 0;
  Pose2 pose;                               // live estimate, map frame
  const WorldSnapshot* snapshot = nullptr;  // newest snapshot (sequence 0: none yet)
  bool snapshot_is_new = false;             // taken during this tick
  const algos::MotionStatus* motion = nullptr;
};

// The mission's door to the engine: plans go to the one motion planner; the uncertainty reference
// names the keyframe (a lighthouse) against which the engine reports the latest keyframe's
// relative uncertainty in the snapshot.
class MotionPort {
 public:
  virtual ~MotionPort() = default;
  virtual void send(const algos::Plan& plan) = 0;
  virtual void cancel() = 0;
  virtual void set_uncertainty_reference(std::uint32_t keyframe_id) = 0;
};

enum class MissionState { running, succeeded, failed };

class Mission {
 public:
  virtual ~Mission() = default;
  virtual const char* name() const = 0;
  // Bytes the mission reserves at start-up (its share of the memory budget).
  virtual std::size_t bytes_required() const = 0;
  // One run-to-completion step per tick.
  virtual void tick(const MissionInput& input, MotionPort& motion) = 0;
  virtual MissionState state() const = 0;
  // Why the mission ended (a string literal), or "" while running.
  virtual const char* termination() const = 0;
  // Work units done since reserve() (searches, costmap cells, ...): the engine charges each
  // tick's growth to the mission stage of its tick accounting. A mission whose steps are O(1)
  // may keep the default.
  virtual std::uint64_t work_units() const { return 0; }
  // The phase a keyframe taken now belongs to (saved with the map, so that relocalisations
  // against it can be told apart by the phase that made the view). Read by the engine only to
  // tag keyframes: no decision depends on it.
  virtual algos::KeyframePhase keyframe_phase() const { return algos::KeyframePhase::none; }
};

// Whether the motion planner has ended plan `plan_id` (in this status, or just before it:
// status.previous), and with which outcome. Every mission reads its plans' ends this way.
bool motion_plan_ended(const algos::MotionStatus& status, std::uint32_t plan_id,
                       algos::MotionOutcome& outcome);
// Drops the path's leading waypoints in occupied cells of `grid` (the robot stands in one); false
// when none is left or a later waypoint is occupied: no plan enters an occupied cell.
bool clear_path_start(const algos::OccupancyGrid& grid, algos::Plan& plan);

// Why a tick's input cannot be used, or nullptr when it can: no motion status or no snapshot, a
// non-finite pose, time going backwards once started, or a snapshot grid of another geometry than
// the one the mission reserved for. The reasons are the safe-stop reasons fsm/README.md lists.
const char* mission_input_problem(const MissionInput& input, bool started, hal::TimeNs last_now_ns,
                                  int grid_width, int grid_height, double grid_resolution_m,
                                  Point2 grid_origin);

}  // namespace sae::fsm
