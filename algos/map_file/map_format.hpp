#pragma once
// The saved-map file's layout: a finished map written at the end of a run and loaded at the start
// of a later one, so that the robot can relocalise against it. It holds the occupancy grid
// (options, geometry and log-odds cells), the keyframes' map-frame poses and ids (not their scans),
// the pose graph (nodes, edges with kind and information, anchor) and the keyframe features.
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
// The writer is saved_map.hpp, the reader loaded_map.hpp, each section's payload sections.hpp.
#include <array>
#include <cstddef>
#include <cstdint>

namespace sae::algos::map_file {

constexpr std::uint32_t kSavedMapFormatVersion = 3;
constexpr std::uint32_t kSavedMapOldestReadableVersion = 2;  // read with every phase none
// The largest saved-map file a reader accepts (a default-capacity map is a few tens of MB).
constexpr std::uint64_t kMaxSavedMapBytes = std::uint64_t{1} << 30;
constexpr std::size_t kMaxSavedMapOriginBytes = 65536;

constexpr char kMagic[6] = {'S', 'A', 'E', 'M', 'A', 'P'};
constexpr std::size_t kFileHeaderBytes = 6 + 4 + 4;  // magic, version, section count
constexpr std::size_t kSectionHeaderBytes = 4 + 8;   // tag, payload length
constexpr std::size_t kSectionTrailerBytes = 4;      // CRC-32

constexpr std::uint32_t make_tag(char a, char b, char c, char d) {
  return static_cast<std::uint32_t>(static_cast<unsigned char>(a)) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b)) << 8 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(c)) << 16 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(d)) << 24;
}
constexpr std::uint32_t kGridTag = make_tag('G', 'R', 'I', 'D');
constexpr std::uint32_t kKeyframesTag = make_tag('K', 'E', 'Y', 'F');
constexpr std::uint32_t kGraphTag = make_tag('G', 'R', 'P', 'H');
constexpr std::uint32_t kFeaturesTag = make_tag('F', 'E', 'A', 'T');
constexpr std::uint32_t kOriginTag = make_tag('O', 'R', 'I', 'G');
// The required sections in file order.
constexpr std::array<std::uint32_t, 4> kSectionOrder = {kGridTag, kKeyframesTag, kGraphTag,
                                                        kFeaturesTag};

}  // namespace sae::algos::map_file
