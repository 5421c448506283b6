#pragma once
// The engine as the harnesses that configure one size it: an 8 m x 8 m map and capacities a
// small fraction of the defaults, so that a run (or a loaded map) stays fast under the sanitizers.
#include <cstddef>

#include "engine/engine_options.hpp"

namespace sae::fuzz {

// Room for `keyframes` keyframes, four pose-graph edges each (odometry and loop closures), and
// `stored_keyframes` views in the visual store.
inline engine::EngineOptions small_engine_options(std::size_t keyframes,
                                                  std::size_t stored_keyframes) {
  engine::EngineOptions o;
  o.map.width_m = 8.0;
  o.map.height_m = 8.0;
  o.keyframes.capacity = keyframes;
  o.slam.max_edges = 4 * keyframes;
  o.visual.store_capacity_keyframes = stored_keyframes;
  return o;
}

}  // namespace sae::fuzz
