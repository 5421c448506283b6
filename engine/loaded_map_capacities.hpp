#pragma once
// The engine's options as what a loaded map may hold (algos/map_file/loaded_map_capacities.hpp).
#include "algos/map_file/loaded_map_capacities.hpp"
#include "engine/engine_options.hpp"

namespace sae::engine {

// The capacities a map saved by an engine configured with `options` needs (its grid, keyframe and
// edge capacities and its feature store). algos::map_file::fitted_capacities() lowers them to a
// file's counts.
algos::map_file::LoadedMapCapacities loaded_map_capacities(const EngineOptions& options);

}  // namespace sae::engine
