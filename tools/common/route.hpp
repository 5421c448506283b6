#pragma once
// A scripted tour of a world for sae-sim's `route` strategy (before and beside the explorer):
// chosen on the true world by the tool, like a person drawing a route, and handed to the engine as
// map-frame waypoints. The engine's algorithms never see the world itself.
#include <vector>

#include "hal/support/pose2.hpp"
#include "platform/sim/world.hpp"

namespace sae::tools {

struct TourOptions {
  double clearance_m = 0.30;  // the route keeps at least this from obstacles (radius + margin)
  double spacing_m = 0.25;    // waypoint spacing
  int max_targets = 10;       // places visited (rooms, or spread-out reachable cells)
};

// Start -> each target -> start, as map-frame waypoints (the map frame is the true start pose).
// Empty when nothing is reachable.
std::vector<Point2> scripted_tour(const sim::World& world, const TourOptions& options);

}  // namespace sae::tools
