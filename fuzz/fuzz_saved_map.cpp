// Fuzzes the saved-map reader (load_map_bytes) on arbitrary bytes. abort() on any violated
// invariant: a refusal names the input and leaves nothing loaded; an accepted map fits its
// reserved capacities and holds only finite values.
//
// Each input is read twice: as it is (the CRC check refuses almost every mutation of a section),
// and with every section's CRC recomputed by the harness, so that mutated payloads reach the
// section parsers (grid, keyframes, graph, features) instead of stopping at the checksum.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "algos/map_file/loaded_map.hpp"
#include "fuzz/saved_map_crc.hpp"

using namespace sae;

namespace {

void require(bool condition) {
  if (!condition) std::abort();
}

bool finite(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw);
}

algos::map_file::LoadedMap& reserved_map() {
  static algos::map_file::LoadedMap map;
  static const bool reserved = [] {
    algos::map_file::LoadedMapCapacities capacities;
    capacities.max_grid_cells = 160 * 160;
    capacities.max_keyframes = 256;
    capacities.graph.max_nodes = 256;
    capacities.graph.max_edges = 1024;
    capacities.features.capacity_keyframes = 16;
    capacities.features.max_features = 160;
    return static_cast<bool>(map.reserve(capacities));
  }();
  require(reserved);
  return map;
}

void check_one(const std::uint8_t* data, std::size_t size) {
  algos::map_file::LoadedMap& map = reserved_map();
  const Status s = algos::map_file::load_map_bytes(data, size, "fuzz-input", map);
  if (!s) {
    require(!map.loaded());
    require(s.message().find("fuzz-input") != std::string::npos);
    return;
  }
  require(map.loaded());
  const algos::map_file::LoadedMapCapacities& c = map.capacities();
  require(static_cast<std::size_t>(map.grid().width()) *
              static_cast<std::size_t>(map.grid().height()) <=
          c.max_grid_cells);
  for (float cell : map.grid().cells()) require(std::isfinite(cell));
  require(map.keyframes().size() <= c.max_keyframes);
  for (const auto& k : map.keyframes()) require(finite(k.pose));
  require(map.graph().node_count() <= c.graph.max_nodes);
  for (std::size_t i = 0; i < map.graph().node_count(); ++i) require(finite(map.graph().pose(i)));
  for (std::size_t e = 0; e < map.graph().edge_count(); ++e) {
    const auto& edge = map.graph().edge(e);
    require(edge.from >= 0 && static_cast<std::size_t>(edge.from) < map.graph().node_count());
    require(edge.to >= 0 && static_cast<std::size_t>(edge.to) < map.graph().node_count());
  }
  require(map.features().size() <= c.features.capacity_keyframes);
  for (std::size_t slot = 0; slot < map.features().size(); ++slot) {
    const auto& f = map.features().features(slot);
    require(f.size() <= c.features.max_features);
    for (std::size_t i = 0; i < f.size(); ++i)
      if (f.point(i).valid) require(std::isfinite(f.point(i).x_m) && std::isfinite(f.point(i).z_m));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  check_one(data, size);
  static std::vector<std::uint8_t> fixed;
  fixed.assign(data, data + size);
  fuzz::recompute_section_crcs(fixed);
  if (!std::equal(fixed.begin(), fixed.end(), data)) check_one(fixed.data(), fixed.size());
  return 0;
}
