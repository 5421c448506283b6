#include "algos/slam/pose_graph.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <string>

#include "hal/support/enum_name.hpp"

namespace sae::algos::slam {

const char* to_string(GraphStatus status) {
  return enum_name(
      status,
      {"ok", "node capacity reached", "edge capacity reached", "edge endpoint is not a node",
       "edge connects a node to itself", "non-finite value",
       "information matrix not positive definite", "graph not reserved"},
      "unknown");
}

void require_graph_capacity(ValidationReport& report, std::size_t max_nodes, std::size_t max_edges,
                            int limit_bits) {
  const std::size_t limit = std::size_t{1} << limit_bits;
  const std::string limit_text = "2^" + std::to_string(limit_bits);
  report.require(max_nodes >= 1 && max_nodes <= limit,
                 "max_nodes=" + std::to_string(max_nodes) + " must be in [1, " + limit_text + "]");
  report.require(max_edges <= limit,
                 "max_edges=" + std::to_string(max_edges) + " must be in [0, " + limit_text + "]");
}

Status PoseGraphOptions::validate() const {
  ValidationReport report("PoseGraph");
  require_graph_capacity(report, max_nodes, max_edges, 30);
  return report.status();
}

std::size_t PoseGraph::bytes_required(const PoseGraphOptions& options) {
  return FixedVector<PoseNode>::bytes_for(options.max_nodes) +
         FixedVector<PoseEdge>::bytes_for(options.max_edges);
}

Status PoseGraph::reserve(const PoseGraphOptions& options) {
  const Status valid = options.validate();
  if (!valid) return valid;
  nodes_.reserve_capacity(options.max_nodes);
  edges_.reserve_capacity(options.max_edges);
  anchor_ = 0;
  reserved_ = true;
  return Status::ok();
}

void PoseGraph::clear() {
  nodes_.clear();
  edges_.clear();
  anchor_ = 0;
}

static bool finite_pose(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.yaw);
}

bool information_is_valid(const Eigen::Matrix3d& information) {
  if (!information.allFinite()) return false;
  const double scale = information.cwiseAbs().maxCoeff();
  if (!(scale > 0.0)) return false;
  if ((information - information.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) return false;
  const Eigen::LLT<Eigen::Matrix3d> llt(information);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Matrix3d l = llt.matrixL();
  for (int k = 0; k < 3; ++k) {
    if (!(l(k, k) > 0.0) || !std::isfinite(l(k, k))) return false;
  }
  return true;
}

GraphStatus PoseGraph::add_node(const Pose2& pose, std::int64_t timestamp_ns, std::uint8_t phase,
                                std::int32_t* index_out, std::int64_t external_id) {
  if (!reserved_) return GraphStatus::not_reserved;
  if (!finite_pose(pose)) return GraphStatus::non_finite;
  PoseNode node;
  node.pose = {pose.x, pose.y, wrap_angle(pose.yaw)};
  node.timestamp_ns = timestamp_ns;
  node.phase = phase;
  node.external_id = external_id;
  if (!nodes_.push_back(node)) return GraphStatus::nodes_full;
  if (index_out != nullptr) *index_out = static_cast<std::int32_t>(nodes_.size() - 1);
  return GraphStatus::ok;
}

GraphStatus PoseGraph::add_edge(std::int32_t from, std::int32_t to, const Pose2& measurement,
                                const Eigen::Matrix3d& information, EdgeKind kind) {
  if (!reserved_) return GraphStatus::not_reserved;
  const auto n = static_cast<std::int32_t>(nodes_.size());
  if (from < 0 || to < 0 || from >= n || to >= n) return GraphStatus::missing_node;
  if (from == to) return GraphStatus::self_loop;
  if (!finite_pose(measurement) || !information.allFinite()) return GraphStatus::non_finite;
  if (!information_is_valid(information)) return GraphStatus::not_positive_definite;
  if (edges_.full()) return GraphStatus::edges_full;
  PoseEdge edge;
  edge.from = from;
  edge.to = to;
  edge.measurement = {measurement.x, measurement.y, wrap_angle(measurement.yaw)};
  edge.information = 0.5 * (information + information.transpose());
  edge.kind = kind;
  edges_.push_back(edge);
  return GraphStatus::ok;
}

GraphStatus PoseGraph::set_anchor(std::int32_t node) {
  if (node < 0 || static_cast<std::size_t>(node) >= nodes_.size()) return GraphStatus::missing_node;
  anchor_ = node;
  return GraphStatus::ok;
}

std::size_t PoseGraph::loop_closure_count() const {
  std::size_t count = 0;
  for (const PoseEdge& e : edges_) count += e.kind == EdgeKind::loop_closure ? 1 : 0;
  return count;
}

}  // namespace sae::algos::slam
