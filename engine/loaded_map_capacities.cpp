#include "engine/loaded_map_capacities.hpp"

namespace sae::engine {

algos::map_file::LoadedMapCapacities loaded_map_capacities(const EngineOptions& options) {
  algos::map_file::LoadedMapCapacities c;
  c.max_grid_cells = algos::OccupancyGrid::bytes_required(options.map) / sizeof(float);
  c.max_keyframes = options.keyframes.capacity;
  c.graph.max_nodes = options.keyframes.capacity;
  c.graph.max_edges = options.slam.max_edges;
  c.features.capacity_keyframes = options.visual.store_capacity_keyframes;
  c.features.max_features = options.visual.stored_features;
  return c;
}

}  // namespace sae::engine
