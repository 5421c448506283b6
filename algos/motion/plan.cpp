#include "algos/motion/plan.hpp"

#include "hal/support/enum_name.hpp"

namespace sae::algos {

const char* to_string(PlanKind kind) {
  return enum_name(kind, {"follow_path", "rotate_to_yaw", "rotate_full_turn", "stop"}, "unknown");
}

bool Plan::assign_from(const Plan& other) {
  if (&other == this) return true;
  kind = other.kind;
  final_yaw_rad = other.final_yaw_rad;
  rotation_rad = other.rotation_rad;
  rotation_rate_rad_s = other.rotation_rate_rad_s;
  position_tolerance_m = other.position_tolerance_m;
  yaw_tolerance_rad = other.yaw_tolerance_rad;
  timeout_s = other.timeout_s;
  plan_id = other.plan_id;
  planner_id = other.planner_id;
  // Element by element: FixedVector's copy assignment would also copy the other's capacity.
  path.clear();
  for (const Point2& waypoint : other.path) {
    if (!path.push_back(waypoint)) return false;
  }
  return true;
}

}  // namespace sae::algos
