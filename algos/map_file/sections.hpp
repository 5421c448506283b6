#pragma once
// Each required section's payload (map_format.hpp), writer and reader side by side in one file per
// section, so that a change to a section's layout is made once on both sides: grid_section.cpp,
// keyframe_section.cpp, graph_section.cpp, feature_section.cpp. A writer refuses what could not be
// read again (non-finite values); a reader refuses what exceeds the loaded map's capacities.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "algos/map_file/loaded_map.hpp"
#include "algos/map_file/loaded_map_capacities.hpp"
#include "algos/map_file/section_framing.hpp"
#include "algos/mapping/keyframe_store.hpp"
#include "algos/mapping/occupancy_grid.hpp"
#include "algos/perception/feature_store.hpp"
#include "algos/slam/pose_graph.hpp"
#include "hal/support/byte_stream.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/status.hpp"

namespace sae::algos::map_file::detail {

constexpr std::size_t kGridHeaderBytes = 9 * 8 + 2 * 4 + 2 * 8;
constexpr std::size_t kKeyframeBytes = 4 + 8 + 1 + 3 * 8;
constexpr std::size_t kNodeBytes = 3 * 8 + 8 + 8 + 1;
constexpr std::size_t kEdgeBytes = 2 * 4 + 3 * 8 + 6 * 8 + 1;

inline bool finite_pose(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw);
}

// Format 2 wrote a phase byte no engine set: its keyframes and graph nodes are read as phase none
// (algos::KeyframePhase), whatever the byte.
inline std::uint8_t phase_of(std::uint32_t version, std::uint8_t stored) {
  return version < 3 ? static_cast<std::uint8_t>(algos::KeyframePhase::none) : stored;
}

Status write_grid(const algos::OccupancyGrid& grid, ByteWriter& w);
Status read_grid(SectionReader& s, const LoadedMapCapacities& caps, algos::OccupancyGrid& grid);

Status write_keyframes(const algos::KeyframeStore& keyframes, ByteWriter& w);
Status read_keyframes(SectionReader& s, const LoadedMapCapacities& caps, std::uint32_t version,
                      FixedVector<MapKeyframe>& keyframes);

// A null `graph` is written as an empty graph.
Status write_graph(const algos::slam::PoseGraph* graph, ByteWriter& w);
Status read_graph(SectionReader& s, const LoadedMapCapacities& caps, std::uint32_t version,
                  algos::slam::PoseGraph& graph);

// A null `store` is written as no keyframes; `data` is what `w` writes into (each record is read
// back from it).
Status write_features(const algos::FeatureStore* store, ByteWriter& w,
                      std::vector<std::uint8_t>& data);
// Reads through its own windows of `bytes` (one keyframe record at a time), not one of the whole
// payload.
Status read_features(MapBytes& bytes, SectionReader& s, const LoadedMapCapacities& caps,
                     algos::FeatureStore& store, algos::KeyframeFeatures& scratch);

}  // namespace sae::algos::map_file::detail
