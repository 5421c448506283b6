#include "algos/slam/graph_connectivity.hpp"

#include <algorithm>
#include <string>

#include "algos/slam/optimizer.hpp"

namespace sae::algos::slam {

namespace {

std::int32_t find_root(std::vector<std::int32_t>& parent, std::int32_t v) {
  while (parent[static_cast<std::size_t>(v)] != v) {
    const auto up = static_cast<std::size_t>(parent[static_cast<std::size_t>(v)]);
    parent[static_cast<std::size_t>(v)] = parent[up];
    v = parent[static_cast<std::size_t>(v)];
  }
  return v;
}

}  // namespace

namespace detail {

std::string node_name(const PoseGraph& graph, std::int32_t node) {
  return "node index " + std::to_string(node) + " (id " +
         std::to_string(graph.node(static_cast<std::size_t>(node)).external_id) + ")";
}

std::size_t components_with(const PoseGraph& graph, std::vector<std::int32_t>& parent,
                            std::int32_t* unreached) {
  const std::size_t n = graph.node_count();
  parent.resize(n);
  for (std::size_t i = 0; i < n; ++i) parent[i] = static_cast<std::int32_t>(i);
  std::size_t components = n;
  for (std::size_t k = 0; k < graph.edge_count(); ++k) {
    const std::int32_t a = find_root(parent, graph.edge(k).from);
    const std::int32_t b = find_root(parent, graph.edge(k).to);
    if (a != b) {
      parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
      --components;
    }
  }
  if (unreached != nullptr) {
    *unreached = -1;
    if (n > 0) {
      const std::int32_t root = find_root(parent, graph.anchor());
      for (std::size_t i = 0; i < n; ++i) {
        if (find_root(parent, static_cast<std::int32_t>(i)) != root) {
          *unreached = static_cast<std::int32_t>(i);
          break;
        }
      }
    }
  }
  return components;
}

Status disconnected_error(const PoseGraph& graph, std::size_t components, std::int32_t unreached) {
  return Status::error("pose graph is disconnected: " + std::to_string(components) +
                       " components; " + node_name(graph, unreached) +
                       " has no path to the anchor " + node_name(graph, graph.anchor()) +
                       " (add an edge or optimise each part as its own graph)");
}

}  // namespace detail

std::size_t connected_components(const PoseGraph& graph, std::int32_t* unreached_node) {
  std::vector<std::int32_t> parent;
  return detail::components_with(graph, parent, unreached_node);
}

}  // namespace sae::algos::slam
