// The "GRPH" section: the pose graph's nodes, edges (kind and information) and anchor.
#include <string>

#include "algos/map_file/sections.hpp"

namespace sae::algos::map_file::detail {

Status write_graph(const algos::slam::PoseGraph* graph, ByteWriter& w) {
  const std::size_t nodes = graph ? graph->node_count() : 0;
  const std::size_t edges = graph ? graph->edge_count() : 0;
  w.u64(nodes);
  w.u64(edges);
  w.i32(graph ? graph->anchor() : 0);
  for (std::size_t i = 0; i < nodes; ++i) {
    const algos::slam::PoseNode& n = graph->node(i);
    if (!finite_pose(n.pose))
      return Status::error("pose graph node " + std::to_string(i) + " pose is not finite");
    w.f64(n.pose.x);
    w.f64(n.pose.y);
    w.f64(n.pose.yaw);
    w.i64(n.timestamp_ns);
    w.i64(n.external_id);
    w.u8(n.phase);
  }
  for (std::size_t i = 0; i < edges; ++i) {
    const algos::slam::PoseEdge& e = graph->edge(i);
    w.i32(e.from);
    w.i32(e.to);
    w.f64(e.measurement.x);
    w.f64(e.measurement.y);
    w.f64(e.measurement.yaw);
    const Eigen::Matrix3d& m = e.information;
    for (double v : {m(0, 0), m(0, 1), m(0, 2), m(1, 1), m(1, 2), m(2, 2)}) w.f64(v);
    w.u8(static_cast<std::uint8_t>(e.kind));
  }
  return Status::ok();
}

Status read_graph(SectionReader& s, const LoadedMapCapacities& caps, std::uint32_t version,
                  algos::slam::PoseGraph& graph) {
  std::uint64_t nodes = 0, edges = 0;
  std::int32_t anchor = 0;
  const std::size_t start = s.in.offset();
  if (!s.in.u64(nodes) || !s.in.u64(edges) || !s.in.i32(anchor))
    return s.error("graph header truncated");
  if (nodes > caps.graph.max_nodes)
    return capacity_error(s, start, nodes, "pose graph nodes", "graph.max_nodes",
                          caps.graph.max_nodes);
  if (edges > caps.graph.max_edges)
    return capacity_error(s, start + 8, edges, "pose graph edges", "graph.max_edges",
                          caps.graph.max_edges);
  if (const Status st = s.expect_remaining(
          nodes * kNodeBytes + edges * kEdgeBytes,
          std::to_string(nodes) + " nodes and " + std::to_string(edges) + " edges");
      !st)
    return st;
  for (std::uint64_t i = 0; i < nodes; ++i) {
    const std::size_t at = s.in.offset();
    Pose2 pose;
    std::int64_t timestamp_ns = 0, external_id = 0;
    std::uint8_t phase = 0;
    s.in.f64(pose.x);
    s.in.f64(pose.y);
    s.in.f64(pose.yaw);
    s.in.i64(timestamp_ns);
    s.in.i64(external_id);
    s.in.u8(phase);
    const algos::slam::GraphStatus added =
        graph.add_node(pose, timestamp_ns, phase_of(version, phase), nullptr, external_id);
    if (added != algos::slam::GraphStatus::ok)
      return s.error_at(at, "node " + std::to_string(i) + ": " + algos::slam::to_string(added));
    // add_node wraps the heading; the saved value is restored bit for bit.
    graph.set_pose(i, pose);
  }
  for (std::uint64_t i = 0; i < edges; ++i) {
    const std::size_t at = s.in.offset();
    std::int32_t from = 0, to = 0;
    Pose2 z;
    double v[6] = {};
    std::uint8_t kind = 0;
    s.in.i32(from);
    s.in.i32(to);
    s.in.f64(z.x);
    s.in.f64(z.y);
    s.in.f64(z.yaw);
    for (double& x : v) s.in.f64(x);
    s.in.u8(kind);
    if (kind > 2)
      return s.error_at(at + kEdgeBytes - 1,
                        "edge " + std::to_string(i) + ": kind " + std::to_string(kind) +
                            " is none of odometry (0), loop closure (1), scan match (2)");
    Eigen::Matrix3d information;
    information << v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5];
    const algos::slam::GraphStatus added =
        graph.add_edge(from, to, z, information, static_cast<algos::slam::EdgeKind>(kind));
    if (added != algos::slam::GraphStatus::ok)
      return s.error_at(at, "edge " + std::to_string(i) + " (" + std::to_string(from) + " -> " +
                                std::to_string(to) + "): " + algos::slam::to_string(added));
  }
  if (nodes > 0 || anchor != 0) {
    if (graph.set_anchor(anchor) != algos::slam::GraphStatus::ok)
      return s.error_at(start + 16, "anchor " + std::to_string(anchor) + " is not a node");
  }
  return Status::ok();
}

}  // namespace sae::algos::map_file::detail
