#pragma once
// Connectivity of a pose graph (union-find over its edges, direction ignored), shared by the
// initial guesses (initial_guess.cpp) and the optimiser's prepare(), which both refuse a graph in
// several parts with the same message. Internal to algos/slam.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "algos/slam/pose_graph.hpp"
#include "hal/support/status.hpp"

namespace sae::algos::slam::detail {

// The number of connected components, with `parent` as the union-find workspace (resized to the
// node count); if `unreached` is not null, one node not connected to the anchor (or -1).
std::size_t components_with(const PoseGraph& graph, std::vector<std::int32_t>& parent,
                            std::int32_t* unreached);
// "node index I (id N)", how errors name a node.
std::string node_name(const PoseGraph& graph, std::int32_t node);
// The error naming an unreached node and the anchor.
Status disconnected_error(const PoseGraph& graph, std::size_t components, std::int32_t unreached);

}  // namespace sae::algos::slam::detail
