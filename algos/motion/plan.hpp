#pragma once
// A motion plan: what the motion planner is asked to do until the plan ends. A plain struct whose
// path storage is reserved once (Plan::reserve); copying a plan into the planner never allocates.
#include <cstddef>
#include <cstdint>
#include <optional>

#include "hal/support/fixed_vector.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

enum class PlanKind : std::uint8_t {
  follow_path = 0,       // drive along `path` to its last waypoint, then turn to final_yaw_rad
  rotate_to_yaw = 1,     // turn in place to final_yaw_rad by the shorter direction
  rotate_full_turn = 2,  // turn in place until rotation_rad of measured rotation has accumulated
  stop = 3,              // brake to standstill
};

const char* to_string(PlanKind kind);

struct Plan {
  PlanKind kind = PlanKind::stop;
  // follow_path: waypoints in the map frame (metres), the goal last. The planner projects the robot
  // onto the path, so the path may start at the robot or a little ahead of it.
  FixedVector<Point2> path;
  // follow_path: yaw to turn to once the last waypoint is reached (none: no final turn).
  // rotate_to_yaw: the target yaw (required).
  std::optional<double> final_yaw_rad;
  // rotate_full_turn: signed accumulated rotation to perform (2*pi = one full counter-clockwise
  // turn, -4*pi = two clockwise turns).
  double rotation_rad = 2.0 * kPi;
  // In-place turn rate for rotate_* plans and the final turn; 0 =
  // MotionOptions::rotation_rate_rad_s.
  double rotation_rate_rad_s = 0.0;
  double position_tolerance_m = 0.10;  // goal reached when the base centre is this close
  double yaw_tolerance_rad = 0.05;     // final yaw / accumulated rotation reached within this
  // Plan time budget; 0 = automatic (MotionOptions timeout_* scaled with path length and rotation).
  double timeout_s = 0.0;
  std::uint32_t plan_id = 0;     // for logging: which plan
  std::uint32_t planner_id = 0;  // for logging: who issued it (frontier, lighthouse, home, ...)

  // Start-up: reserves room for `path_capacity` waypoints.
  void reserve(std::size_t path_capacity) { path.reserve_capacity(path_capacity); }
  static std::size_t bytes_required(std::size_t path_capacity) {
    return FixedVector<Point2>::bytes_for(path_capacity);
  }
  // Copies `other` into this plan without allocating. Returns false (and leaves the path cut at
  // the capacity) when other's path does not fit.
  bool assign_from(const Plan& other);
};

}  // namespace sae::algos
