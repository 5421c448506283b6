#pragma once
// Where a saved map comes from (the "ORIG" section of algos/map_file/map_format.hpp), as sae-sim
// writes and checks it: the world (its name, and a hash of its raster that decides), the build, and
// the settings the map's content depends on (the map.* grid settings and the stored features per
// keyframe). A map from another world would relocalise against places that are not there; one
// from another build or settings may hold what this build reads differently.
#include <cstdint>
#include <string>

#include "engine/engine_options.hpp"
#include "hal/support/status.hpp"
#include "platform/sim/world.hpp"

namespace sae::tools {

// FNV-1a over the raster's size, resolution, origin and cells: the same world file (or seed)
// gives the same value on every machine, and any change of what a run sees changes it.
std::uint64_t world_hash(const sim::World& world);

// `key=value` lines: world, world_hash, build, settings.
std::string saved_map_origin(const sim::World& world, const std::string& world_name,
                             const engine::EngineOptions& options);
// Refuses the map at `path` whose origin `saved` differs from `current` in world_hash, build or
// settings, naming the key and both values. A map saved before origins were recorded (empty
// `saved`) passes.
Status check_saved_map_origin(const std::string& saved, const std::string& current,
                              const std::string& path);

}  // namespace sae::tools
