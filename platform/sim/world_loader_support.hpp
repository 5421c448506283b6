#pragma once
// What the world loaders (ros_map_loader.cpp, houseexpo_loader.cpp) share. Internal to
// platform/sim.
#include <cstdint>

#include "platform/sim/world.hpp"

namespace sae::sim::loader_detail {

// Map text files are small.
constexpr std::uint64_t kMaxTextBytes = 64u << 20;

// Selects the world start: the free cell with the largest clearance (first in row-major order on
// ties), facing +x. Needs clearance_m. False when no cell is free.
bool choose_start_by_clearance(World& world);

}  // namespace sae::sim::loader_detail
