#pragma once
// SE(2) keyframe pose graph: nodes (pose estimate, timestamp, phase tag), odometry and loop-closure
// edges with 3x3 information matrices in (x, y, theta) order, and one fixed anchor node that
// removes the gauge freedom. Storage is reserved once from PoseGraphOptions; adding past a
// capacity returns GraphStatus::nodes_full / edges_full and changes nothing.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>

#include "hal/support/fixed_vector.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/status.hpp"

namespace sae::algos::slam {

// odometry: consecutive keyframes' dead reckoning; loop_closure: a verified visual closure;
// scan_match: two nearby keyframes' depth scans matched (ICP), added beside the odometry.
enum class EdgeKind : std::uint8_t { odometry = 0, loop_closure = 1, scan_match = 2 };

enum class GraphStatus : std::uint8_t {
  ok = 0,
  nodes_full,             // node capacity reached; nothing added
  edges_full,             // edge capacity reached; nothing added
  missing_node,           // edge endpoint is not a node index of this graph
  self_loop,              // edge from a node to itself
  non_finite,             // NaN or infinity in a pose, measurement or information entry
  not_positive_definite,  // information matrix not symmetric positive definite
  not_reserved,           // reserve() was not called
};
const char* to_string(GraphStatus status);

struct PoseGraphOptions {
  std::size_t max_nodes = 8192;   // keyframes
  std::size_t max_edges = 32768;  // odometry + loop closures
  Status validate() const;
};

// The graph capacities a validate() checks (the pose graph's, the optimiser's): max_nodes within
// [1, 2^limit_bits] and max_edges within [0, 2^limit_bits].
void require_graph_capacity(ValidationReport& report, std::size_t max_nodes, std::size_t max_edges,
                            int limit_bits);

struct PoseNode {
  Pose2 pose;                     // current estimate in the map frame (m, m, rad)
  std::int64_t timestamp_ns = 0;  // keyframe time
  std::int64_t external_id = 0;   // id in a file, or the caller's id; not used by the solver
  std::uint8_t phase = 0;         // small caller-defined tag (exploration phase, session, ...)
};

struct PoseEdge {
  std::int32_t from = 0;                                      // node index i
  std::int32_t to = 0;                                        // node index j
  Pose2 measurement;                                          // Z_ij: pose of j in the frame of i
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();  // (x, y, theta) order
  EdgeKind kind = EdgeKind::odometry;
};

class PoseGraph {
 public:
  static std::size_t bytes_required(const PoseGraphOptions& options);
  // Start-up: reserves all storage and clears the graph. The anchor becomes node 0.
  Status reserve(const PoseGraphOptions& options);
  void clear();

  // Appends a node; on success *index_out (if given) receives its index.
  GraphStatus add_node(const Pose2& pose, std::int64_t timestamp_ns, std::uint8_t phase,
                       std::int32_t* index_out = nullptr, std::int64_t external_id = 0);
  // Appends an edge after checking endpoints, finiteness and positive definiteness (LLT of the
  // symmetrised matrix; an asymmetric matrix is refused as not positive definite).
  GraphStatus add_edge(std::int32_t from, std::int32_t to, const Pose2& measurement,
                       const Eigen::Matrix3d& information, EdgeKind kind);

  // The anchor node is held fixed by the optimiser (default 0).
  GraphStatus set_anchor(std::int32_t node);
  std::int32_t anchor() const { return anchor_; }

  std::size_t node_count() const { return nodes_.size(); }
  std::size_t edge_count() const { return edges_.size(); }
  std::size_t node_capacity() const { return nodes_.capacity(); }
  std::size_t edge_capacity() const { return edges_.capacity(); }
  const PoseNode& node(std::size_t i) const { return nodes_[i]; }
  const PoseEdge& edge(std::size_t i) const { return edges_[i]; }
  const Pose2& pose(std::size_t i) const { return nodes_[i].pose; }
  void set_pose(std::size_t i, const Pose2& pose) { nodes_[i].pose = pose; }
  // Counts loop closures (every edge whose kind is loop_closure).
  std::size_t loop_closure_count() const;

 private:
  FixedVector<PoseNode> nodes_;
  FixedVector<PoseEdge> edges_;
  std::int32_t anchor_ = 0;
  bool reserved_ = false;
};

// True when all 9 entries are finite, the matrix is symmetric (relative 1e-9) and its LLT succeeds
// with strictly positive pivots.
bool information_is_valid(const Eigen::Matrix3d& information);

}  // namespace sae::algos::slam
