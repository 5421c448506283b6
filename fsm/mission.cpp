#include "fsm/mission.hpp"

#include <cmath>

namespace sae::fsm {

const char* mission_input_problem(const MissionInput& input, bool started, hal::TimeNs last_now_ns,
                                  int grid_width, int grid_height, double grid_resolution_m,
                                  Point2 grid_origin) {
  if (input.motion == nullptr) return "invalid input: no motion status";
  if (input.snapshot == nullptr) return "invalid input: no world snapshot";
  if (!std::isfinite(input.pose.x) || !std::isfinite(input.pose.y) ||
      !std::isfinite(input.pose.yaw))
    return "invalid input: non-finite robot pose";
  if (started && input.now_ns < last_now_ns) return "invalid input: time went backwards";
  const algos::OccupancyGrid& g = input.snapshot->grid;
  if (g.width() != grid_width || g.height() != grid_height ||
      g.resolution_m() != grid_resolution_m || g.origin().x != grid_origin.x ||
      g.origin().y != grid_origin.y)
    return "invalid input: snapshot grid geometry differs from the one given to reserve()";
  return nullptr;
}

}  // namespace sae::fsm
