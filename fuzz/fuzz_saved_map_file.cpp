// Fuzzes a saved map opened from a path, as sae-sim --load-map does: the file's bytes size the
// reservation (fitted_capacities on the bytes, within a small engine's configured
// capacities), then load_map() reads the file. Each input is written to a scratch file twice: as
// it is, and with every section's CRC recomputed (so mutated payloads reach the parsers).
// abort() on any violated invariant:
//  - the capacities read from the file never exceed the configured ones and always validate;
//  - load_map(path) and load_map_bytes() on the same bytes agree (accepted or refused, and on the
//    message with the name in place of the path);
//  - a refusal names the file and leaves nothing loaded; an accepted map fits its reservation.
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "algos/map_file/loaded_map.hpp"
#include "engine/engine_options.hpp"
#include "engine/loaded_map_capacities.hpp"
#include "fuzz/fuzz_engine_options.hpp"
#include "fuzz/fuzz_input.hpp"
#include "fuzz/saved_map_crc.hpp"

using namespace sae;
using sae::fuzz::require;

namespace {

const engine::EngineOptions& small_engine() {
  static const engine::EngineOptions options = [] {
    engine::EngineOptions o = fuzz::small_engine_options(256, 16);
    o.visual.stored_features = 160;
    return o;
  }();
  return options;
}

std::string replace_all(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos;
       at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
  return text;
}

void check_one(const std::vector<std::uint8_t>& bytes) {
  const std::string path = fuzz::write_scratch_file("map.saemap", bytes.data(), bytes.size());
  const algos::map_file::LoadedMapCapacities configured =
      engine::loaded_map_capacities(small_engine());
  const algos::map_file::LoadedMapCapacities c =
      algos::map_file::fitted_capacities(configured, bytes.data(), bytes.size());
  require(c.max_grid_cells <= configured.max_grid_cells);
  require(c.max_keyframes <= configured.max_keyframes);
  require(c.graph.max_nodes <= configured.graph.max_nodes);
  require(c.graph.max_edges <= configured.graph.max_edges);
  require(c.features.capacity_keyframes <= configured.features.capacity_keyframes);
  require(c.features.max_features <= configured.features.max_features);
  require(static_cast<bool>(c.validate()));

  algos::map_file::LoadedMap from_file, from_bytes;
  require(static_cast<bool>(from_file.reserve(c)));
  require(static_cast<bool>(from_bytes.reserve(c)));
  const Status file_status = algos::map_file::load_map(path, from_file);
  const Status bytes_status =
      algos::map_file::load_map_bytes(bytes.data(), bytes.size(), "fuzz-bytes", from_bytes);
  require(static_cast<bool>(file_status) == static_cast<bool>(bytes_status));
  if (!file_status) {
    require(!from_file.loaded());
    require(file_status.message().find(path) != std::string::npos);
    require(replace_all(file_status.message(), path, "fuzz-bytes") == bytes_status.message());
    return;
  }
  require(from_file.loaded());
  require(static_cast<std::size_t>(from_file.grid().width()) *
              static_cast<std::size_t>(from_file.grid().height()) <=
          c.max_grid_cells);
  require(from_file.keyframes().size() == from_bytes.keyframes().size());
  require(from_file.keyframes().size() <= c.max_keyframes);
  require(from_file.graph().node_count() <= c.graph.max_nodes);
  require(from_file.graph().edge_count() <= c.graph.max_edges);
  require(from_file.features().size() <= c.features.capacity_keyframes);
  require(from_file.grid().cells() == from_bytes.grid().cells());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> bytes(data, data + size);
  check_one(bytes);
  fuzz::recompute_section_crcs(bytes);
  if (!std::equal(bytes.begin(), bytes.end(), data)) check_one(bytes);
  return 0;
}
