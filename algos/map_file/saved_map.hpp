#pragma once
// Writing the saved-map file (map_format.hpp) at the end of a run. Saving is a shutdown
// operation: it allocates a file-sized buffer. Every error names the file, never a crash.
#include <string>

#include "algos/map_file/map_format.hpp"
#include "algos/mapping/keyframe_store.hpp"
#include "algos/mapping/occupancy_grid.hpp"
#include "algos/perception/feature_store.hpp"
#include "algos/slam/pose_graph.hpp"
#include "hal/support/status.hpp"

namespace sae::algos::map_file {

// What save_map() writes, borrowed from the running engine. `grid` and `keyframes` are required;
// a null `graph` or `features` is written as an empty section (a run without SLAM or camera).
struct SavedMapView {
  const algos::OccupancyGrid* grid = nullptr;
  const algos::KeyframeStore* keyframes = nullptr;
  const algos::slam::PoseGraph* graph = nullptr;
  const algos::FeatureStore* features = nullptr;
};

// Writes `map` to `path` (through `path`.tmp and a rename, so that a failed save leaves an older
// map intact). Refuses non-finite cells or poses: such a map could not be loaded again. `origin`
// is the "ORIG" section's text (empty: no such section).
Status save_map(const SavedMapView& map, const std::string& path, const std::string& origin = "");

}  // namespace sae::algos::map_file
