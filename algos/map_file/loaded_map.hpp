#pragma once
// Loading the saved-map file (map_format.hpp) at the start of a run, into storage reserved once
// from LoadedMapCapacities (loaded_map_capacities.hpp). Loading is a start-up operation: from a
// path it allocates a window of at most one section other than the features, and messages. A
// file with more than the capacities is refused with a message naming what exceeds which
// capacity. Every error names the file and the byte offset (and the section), never a crash.
#include <cstddef>
#include <cstdint>
#include <string>

#include "algos/map_file/loaded_map_capacities.hpp"
#include "algos/map_file/map_format.hpp"
#include "algos/mapping/occupancy_grid.hpp"
#include "algos/perception/feature_store.hpp"
#include "algos/perception/keyframe_features.hpp"
#include "algos/slam/pose_graph.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/status.hpp"

namespace sae::algos::map_file {

namespace detail {
class MapBytes;  // the loader's source: bytes in memory or the file (map_bytes.hpp)
}  // namespace detail

// One keyframe of a loaded map: what relocalisation needs, without the scan.
struct MapKeyframe {
  std::uint32_t id = 0;
  std::int64_t stamp_ns = 0;
  Pose2 pose;              // map frame
  std::uint8_t phase = 0;  // algos::KeyframePhase it was taken in
};

// The storage a saved map is loaded into, reserved once at start-up.
class LoadedMap {
 public:
  static std::size_t bytes_required(const LoadedMapCapacities& capacities);
  // Start-up: reserves every capacity; the map is empty (loaded() false) until load_map().
  Status reserve(const LoadedMapCapacities& capacities);
  // Forgets the loaded map (keeps the storage).
  void clear();

  bool reserved() const { return reserved_; }
  bool loaded() const { return loaded_; }
  const LoadedMapCapacities& capacities() const { return capacities_; }
  const algos::OccupancyGrid& grid() const { return grid_; }
  const FixedVector<MapKeyframe>& keyframes() const { return keyframes_; }
  const algos::slam::PoseGraph& graph() const { return graph_; }
  const algos::FeatureStore& features() const { return features_; }
  // The "ORIG" section's text; empty when the file has none.
  const std::string& origin() const { return origin_; }

 private:
  friend Status load_map(const std::string& path, LoadedMap& out);
  friend Status load_map_bytes(const std::uint8_t* data, std::size_t size, const std::string& name,
                               LoadedMap& out);
  // Both read through this, so that a file and its bytes in memory give the same outcome and
  // messages (`name` names the file in them).
  Status load_from(detail::MapBytes& bytes, const std::string& name);
  LoadedMapCapacities capacities_;
  algos::OccupancyGrid grid_;
  FixedVector<MapKeyframe> keyframes_;
  algos::slam::PoseGraph graph_;
  algos::FeatureStore features_;
  algos::KeyframeFeatures scratch_;  // one keyframe's features on their way into features_
  std::string origin_;
  bool reserved_ = false;
  bool loaded_ = false;
};

// Loads the saved map at `path` into `out` (reserved by the caller), reading the file a piece at
// a time (a section, or one keyframe record of the features) instead of holding a copy of it
// beside the map. On error `out` holds no map (loaded() false) and the message names the file,
// the byte offset and what is wrong.
Status load_map(const std::string& path, LoadedMap& out);
// The same on bytes already in memory; `name` stands for the file name in messages.
Status load_map_bytes(const std::uint8_t* data, std::size_t size, const std::string& name,
                      LoadedMap& out);

}  // namespace sae::algos::map_file
