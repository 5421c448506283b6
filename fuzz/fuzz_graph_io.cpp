// Fuzzes the pose-graph reader (read_graph_text) on arbitrary text in all three format modes, then
// runs a few optimiser slices on what it accepted. abort() on any violated invariant: an accepted
// graph has edges between existing, distinct nodes with valid information, finite poses, and the
// counts the reader reports; a refusal names the file; the optimiser never makes poses non-finite.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "algos/slam/graph_io.hpp"
#include "algos/slam/optimizer.hpp"
#include "algos/slam/pose_graph.hpp"

using namespace sae;
using namespace sae::algos::slam;

namespace {

void require(bool condition) {
  if (!condition) std::abort();
}

bool finite(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw);
}

void check_graph(const PoseGraph& graph, const GraphFileInfo& info) {
  require(graph.node_count() > 0);
  require(graph.anchor() >= 0 && static_cast<std::size_t>(graph.anchor()) < graph.node_count());
  require(graph.edge_count() == info.edges);
  if (info.has_vertices) require(graph.node_count() == info.vertices);
  require(info.format == GraphFileFormat::g2o || info.format == GraphFileFormat::toro);
  for (std::size_t i = 0; i < graph.node_count(); ++i) {
    require(finite(graph.pose(i)));
    // Nodes are ordered by id.
    if (i > 0) require(graph.node(i - 1).external_id < graph.node(i).external_id);
  }
  for (std::size_t k = 0; k < graph.edge_count(); ++k) {
    const PoseEdge& e = graph.edge(k);
    require(e.from >= 0 && static_cast<std::size_t>(e.from) < graph.node_count());
    require(e.to >= 0 && static_cast<std::size_t>(e.to) < graph.node_count());
    require(e.from != e.to);
    require(finite(e.measurement));
    require(information_is_valid(e.information));
  }
}

void optimise_a_little(PoseGraph& graph) {
  if (graph.node_count() > 300) return;  // keep one input cheap
  OptimizerOptions options;
  options.max_nodes = graph.node_count();
  options.max_edges = graph.edge_count();
  Optimizer optimizer;
  require(static_cast<bool>(optimizer.reserve(options)));
  const StepReport r = optimizer.step(graph, 3);
  require(r.factorizations <= 3);
  for (std::size_t i = 0; i < graph.node_count(); ++i) require(finite(graph.pose(i)));
  if (r.state == OptimizerState::invalid_graph || r.state == OptimizerState::capacity_reached) {
    require(!optimizer.last_error().empty());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 1 << 16) return 0;
  const std::string text(reinterpret_cast<const char*>(data), size);
  PoseGraphOptions minimum;
  minimum.max_nodes = 16;
  minimum.max_edges = 16;
  for (GraphFileFormat format :
       {GraphFileFormat::automatic, GraphFileFormat::g2o, GraphFileFormat::toro}) {
    PoseGraph graph;
    GraphFileInfo info;
    const Status s = read_graph_text(text, "fuzz.graph", format, &graph, &info, minimum);
    if (!s) {
      require(s.message().rfind("fuzz.graph", 0) == 0);
      continue;
    }
    check_graph(graph, info);
    if (format == GraphFileFormat::automatic) optimise_a_little(graph);
  }
  return 0;
}
