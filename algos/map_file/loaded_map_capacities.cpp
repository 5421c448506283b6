#include "algos/map_file/loaded_map_capacities.hpp"

#include <algorithm>
#include <climits>
#include <cstring>

#include "algos/map_file/map_bytes.hpp"
#include "algos/map_file/map_format.hpp"
#include "hal/support/byte_stream.hpp"

namespace sae::algos::map_file {

namespace {

// The capacities the counts at the start of each section's payload ask for; see the header.
LoadedMapCapacities capacities_in(const LoadedMapCapacities& configured, detail::MapBytes& bytes) {
  LoadedMapCapacities c = configured;
  // Only the counts at the start of each section's payload are read; load_map() checks the rest
  // (CRCs, order, values), and a count above the configured capacity keeps the capacity, so that
  // load_map() refuses the file with the message naming it.
  const std::size_t size = bytes.size();
  ByteReader r;
  char magic[sizeof kMagic] = {};
  if (size < kFileHeaderBytes || !bytes.window(0, kFileHeaderBytes, r) ||
      !r.bytes(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    return c;
  std::uint32_t version = 0, sections = 0;
  r.u32(version);
  r.u32(sections);
  if (version != kSavedMapFormatVersion && version != kSavedMapOldestReadableVersion) return c;
  std::size_t start = kFileHeaderBytes;
  for (std::uint32_t i = 0; i < sections; ++i) {
    std::uint32_t tag = 0;
    std::uint64_t length = 0;
    if (!bytes.window(start, std::min(size - start, kSectionHeaderBytes), r) || !r.u32(tag) ||
        !r.u64(length) || length > size - start - kSectionHeaderBytes)
      return c;
    const std::size_t payload_begin = start + kSectionHeaderBytes;
    ByteReader payload;
    if (!bytes.window(payload_begin, std::min<std::size_t>(static_cast<std::size_t>(length), 16),
                      payload))
      return c;
    std::uint64_t first = 0, second = 0;
    if (payload.u64(first)) {
      if (tag == kKeyframesTag && first <= c.max_keyframes)
        c.max_keyframes = static_cast<std::size_t>(first);
      if (tag == kGraphTag && payload.u64(second) && first <= c.graph.max_nodes &&
          second <= c.graph.max_edges) {
        c.graph.max_nodes = std::max<std::size_t>(1, static_cast<std::size_t>(first));
        c.graph.max_edges = static_cast<std::size_t>(second);
      }
      if (tag == kFeaturesTag && first <= c.features.capacity_keyframes)
        c.features.capacity_keyframes = std::max<std::size_t>(1, static_cast<std::size_t>(first));
    }
    const std::size_t after = size - payload_begin - static_cast<std::size_t>(length);
    if (after < kSectionTrailerBytes) return c;
    start = payload_begin + static_cast<std::size_t>(length) + kSectionTrailerBytes;
  }
  return c;
}

}  // namespace

Status LoadedMapCapacities::validate() const {
  ValidationReport report("loaded map");
  report.require(max_grid_cells >= 1 && max_grid_cells <= static_cast<std::size_t>(INT_MAX),
                 "max_grid_cells = " + std::to_string(max_grid_cells) + " cells is outside [1, " +
                     std::to_string(INT_MAX) + "]");
  report.require(max_keyframes <= 1000000, "max_keyframes = " + std::to_string(max_keyframes) +
                                               " keyframes is outside [0, 1000000]");
  if (const Status s = graph.validate(); !s) report.require(false, s.message());
  if (const Status s = features.validate(); !s) report.require(false, s.message());
  return report.status();
}

LoadedMapCapacities fitted_capacities(const LoadedMapCapacities& configured,
                                      const std::uint8_t* data, std::size_t size) {
  detail::MemoryBytes bytes(data, size);
  return capacities_in(configured, bytes);
}

Status fitted_capacities(const LoadedMapCapacities& configured, const std::string& path,
                         LoadedMapCapacities& out) {
  detail::FileBytes bytes;
  if (const Status s = bytes.open(path); !s) return s;
  out = capacities_in(configured, bytes);
  return Status::ok();
}

}  // namespace sae::algos::map_file
