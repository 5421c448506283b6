#include "platform/sim/world_loader_support.hpp"

namespace sae::sim::loader_detail {

bool choose_start_by_clearance(World& world) {
  std::size_t best = 0;
  float best_clearance = 0.0f;
  for (std::size_t i = 0; i < world.clearance_m.size(); ++i) {
    if (world.clearance_m[i] > best_clearance) {
      best_clearance = world.clearance_m[i];
      best = i;
    }
  }
  if (best_clearance <= 0.0f) return false;
  const int row = static_cast<int>(best / static_cast<std::size_t>(world.width));
  const int column = static_cast<int>(best % static_cast<std::size_t>(world.width));
  const Point2 c = world.center_of(column, row);
  world.start = {c.x, c.y, 0.0};
  return true;
}

}  // namespace sae::sim::loader_detail
