#pragma once
// The saved-map file: a finished map written at the end of a run and loaded at the start of a
// later one, so that the robot can relocalise against it. It holds the occupancy grid (options,
// geometry and log-odds cells), the keyframes' map-frame poses and ids (not their scans), the pose
// graph (nodes, edges with kind and information, anchor) and the keyframe features.
//
// Format version 3, every value little-endian and written field by field. Version 3 gave the
// keyframes' and graph nodes' phase byte its meaning (algos::KeyframePhase: 0 none, 1 discovery,
// 2 refinement; a keyframe's other values are refused); version 2 files, whose phase byte no
// engine set, are read with every phase none; version 1 files (their feature records also held
// keypoints, which the store no longer keeps) are refused.
//   "SAEMAP" | u32 format version | u32 section count | sections
//   section: u32 tag | u64 payload bytes | payload | u32 CRC-32 (zlib polynomial) of tag, length
//            and payload
// Sections (each exactly once, in this order; a section with an unknown tag is checked and
// skipped, so that a later writer may add one without breaking this reader):
//   "GRID": f64 resolution_m, width_m, height_m, log_odds_hit, log_odds_miss, log_odds_min,
//           log_odds_max, free_threshold, occupied_threshold | u32 width_cells |
//           u32 height_cells | f64 origin x, y | f32 log odds per cell, row by row
//   "KEYF": u64 count | per keyframe: u32 id | i64 stamp_ns | u8 phase | f64 x, y, yaw
//   "GRPH": u64 nodes | u64 edges | i32 anchor | per node: f64 x, y, yaw | i64 timestamp_ns |
//           i64 external_id | u8 phase | per edge: i32 from, to | f64 x, y, yaw |
//           f64 information I00 I01 I02 I11 I12 I22 (symmetric, (x, y, theta) order) | u8 kind
//   "FEAT": u64 keyframes | keyframe records of algos/perception/feature_store_io.hpp
// An optional section after them (a reader before it skips it as unknown):
//   "ORIG": u32 bytes | text: where the map comes from, `key=value` lines the tool that saved it
//           writes (world, world_hash, build, settings) and the tool that loads it compares, so
//           that a map of another world, build or settings is refused instead of relocalised in
//           (at most kMaxSavedMapOriginBytes)
//
// Saving and loading are start-up/shutdown operations (saving allocates a file-sized buffer,
// loading from a path a window of at most one section other than the features, and messages).
// Loading fills storage the caller reserved from LoadedMapCapacities: a file with more than that is
// refused with a message naming what exceeds which capacity. Every error names the file and the
// byte offset (and the section), never a crash.
#include <cstddef>
#include <cstdint>
#include <string>

#include "algos/mapping/keyframe_store.hpp"
#include "algos/mapping/occupancy_grid.hpp"
#include "algos/perception/feature_store.hpp"
#include "algos/slam/pose_graph.hpp"
#include "engine/engine_options.hpp"
#include "hal/core/fixed_vector.hpp"
#include "hal/core/pose2.hpp"
#include "hal/core/status.hpp"

namespace sae::engine {

namespace detail {
class MapBytes;  // the loader's source: bytes in memory or the file (saved_map.cpp)
}  // namespace detail

constexpr std::uint32_t kSavedMapFormatVersion = 3;
constexpr std::uint32_t kSavedMapOldestReadableVersion = 2;  // read with every phase none
// The largest saved-map file a reader accepts (a default-capacity map is a few tens of MB).
constexpr std::uint64_t kMaxSavedMapBytes = std::uint64_t{1} << 30;

// What save_map() writes, borrowed from the running engine. `grid` and `keyframes` are required;
// a null `graph` or `features` is written as an empty section (a run without SLAM or camera).
struct SavedMapView {
  const algos::OccupancyGrid* grid = nullptr;
  const algos::KeyframeStore* keyframes = nullptr;
  const algos::slam::PoseGraph* graph = nullptr;
  const algos::FeatureStore* features = nullptr;
};
constexpr std::size_t kMaxSavedMapOriginBytes = 65536;

// Writes `map` to `path` (through `path`.tmp and a rename, so that a failed save leaves an older
// map intact). Refuses non-finite cells or poses: such a map could not be loaded again. `origin`
// is the "ORIG" section's text (empty: no such section).
Status save_map(const SavedMapView& map, const std::string& path, const std::string& origin = "");

struct LoadedMapCapacities {
  std::size_t max_grid_cells = 800 * 800;  // cells (the default 40 m x 40 m grid at 0.05 m)
  std::size_t max_keyframes = 8192;        // keyframe poses
  algos::slam::PoseGraphOptions graph;     // nodes and edges of the pose graph
  algos::FeatureStoreOptions features;     // keyframes with features, features per keyframe

  Status validate() const;
};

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

// The capacities a map saved by an engine configured with `options` needs (its grid, keyframe and
// edge capacities and its feature store).
LoadedMapCapacities loaded_map_capacities(const EngineOptions& options);
// The same, lowered to what the saved map in `data` holds (its keyframes, pose graph nodes and
// edges, keyframes with features), so that a loaded map reserves what it needs and not a whole
// run's capacities (a culled store of 932 keyframes reserves 932 slots, not 1280). A count above
// the configured capacity, or bytes that are not a saved map of this version, keep the
// configured capacities: load_map() then refuses the file and says why.
LoadedMapCapacities loaded_map_capacities(const EngineOptions& options, const std::uint8_t* data,
                                          std::size_t size);
// The same for the saved map at `path`, reading only the headers and counts; an error only when
// the file cannot be opened or read (check_input_file's refusals).
Status loaded_map_capacities(const EngineOptions& options, const std::string& path,
                             LoadedMapCapacities& out);

// Loads the saved map at `path` into `out` (reserved by the caller), reading the file a piece at
// a time (a section, or one keyframe record of the features) instead of holding a copy of it
// beside the map. On error `out` holds no map (loaded() false) and the message names the file,
// the byte offset and what is wrong.
Status load_map(const std::string& path, LoadedMap& out);
// The same on bytes already in memory; `name` stands for the file name in messages.
Status load_map_bytes(const std::uint8_t* data, std::size_t size, const std::string& name,
                      LoadedMap& out);

// CRC-32 as zlib's crc32() computes it (reflected polynomial 0xEDB88320), continuing from `crc`.
std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc = 0);

}  // namespace sae::engine
