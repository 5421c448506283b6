#pragma once
// What a loaded map may hold: the capacities LoadedMap reserves at start-up, and those capacities
// lowered to what a saved map's counts ask for. The caller says what it is configured for (the
// engine translates its options, engine/loaded_map_capacities.hpp); this module knows no engine.
#include <cstddef>
#include <cstdint>
#include <string>

#include "algos/perception/feature_store.hpp"
#include "algos/slam/pose_graph.hpp"
#include "hal/support/status.hpp"

namespace sae::algos::map_file {

struct LoadedMapCapacities {
  std::size_t max_grid_cells = 800 * 800;  // cells (the default 40 m x 40 m grid at 0.05 m)
  std::size_t max_keyframes = 8192;        // keyframe poses
  algos::slam::PoseGraphOptions graph;     // nodes and edges of the pose graph
  algos::FeatureStoreOptions features;     // keyframes with features, features per keyframe

  Status validate() const;
};

// `configured` lowered to what the saved map in `data` holds (its keyframes, pose graph nodes and
// edges, keyframes with features), so that a loaded map reserves what it needs and not a whole
// run's capacities (a culled store of 932 keyframes reserves 932 slots, not 1280). A count above
// the configured capacity, or bytes that are not a saved map of this version, keep the
// configured capacities: load_map() then refuses the file and says why.
LoadedMapCapacities fitted_capacities(const LoadedMapCapacities& configured,
                                      const std::uint8_t* data, std::size_t size);
// The same for the saved map at `path`, reading only the headers and counts; an error only when
// the file cannot be opened or read (check_input_file's refusals).
Status fitted_capacities(const LoadedMapCapacities& configured, const std::string& path,
                         LoadedMapCapacities& out);

}  // namespace sae::algos::map_file
