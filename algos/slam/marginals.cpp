#include "algos/slam/marginals.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <string>

#include "hal/support/deterministic_math.hpp"

namespace sae::algos::slam {

namespace {

bool valid_node(const PoseGraph& graph, std::int32_t node) {
  return node >= 0 && static_cast<std::size_t>(node) < graph.node_count();
}

}  // namespace

Status Marginals::factorize(const PoseGraph& graph, Optimizer& optimizer) {
  graph_ = nullptr;
  optimizer_ = nullptr;
  const Status s = optimizer.factorize_information(graph);
  if (!s) return s.with_context("Marginals::factorize");
  graph_ = &graph;
  optimizer_ = &optimizer;
  const auto size = static_cast<Eigen::Index>(optimizer.variable_count());
  if (rhs_.size() != size) {
    rhs_.resize(size);
    column_.resize(size);
  }
  return Status::ok();
}

Status Marginals::joint_covariance(std::int32_t reference, std::int32_t target,
                                   Eigen::Matrix<double, 6, 6>* covariance) {
  if (graph_ == nullptr) return Status::error("Marginals: factorize() first");
  if (!valid_node(*graph_, reference) || !valid_node(*graph_, target)) {
    return Status::error("Marginals: node " + std::to_string(reference) + " or " +
                         std::to_string(target) + " is not in the graph");
  }
  if (graph_->node_count() != optimizer_->variable_count() / 3 + 1) {
    return Status::error("Marginals: the graph changed since factorize()");
  }
  covariance->setZero();
  const std::int32_t blocks[2] = {optimizer_->variable_block(reference),
                                  optimizer_->variable_block(target)};
  for (int side = 0; side < 2; ++side) {
    if (blocks[side] < 0) continue;  // the anchor is fixed: zero rows and columns
    for (int c = 0; c < 3; ++c) {
      rhs_.setZero();
      rhs_(3 * blocks[side] + c) = 1.0;
      if (!optimizer_->solve_information(rhs_, &column_)) {
        return Status::error("Marginals: solve failed");
      }
      ++solves_;
      for (int other = 0; other < 2; ++other) {
        if (blocks[other] < 0) continue;
        for (int r = 0; r < 3; ++r) {
          (*covariance)(3 * other + r, 3 * side + c) = column_(3 * blocks[other] + r);
        }
      }
    }
  }
  // Symmetrise: the two solves of a cross block differ by rounding only.
  *covariance = 0.5 * (*covariance + covariance->transpose()).eval();
  return Status::ok();
}

Status Marginals::relative_covariance(std::int32_t reference, std::int32_t target,
                                      Eigen::Matrix3d* covariance) {
  Eigen::Matrix<double, 6, 6> joint;
  const Status s = joint_covariance(reference, target, &joint);
  if (!s) return s;
  Eigen::Vector3d e;
  Eigen::Matrix3d ji, jj;
  // Between Xi^-1 Xj: the edge error with an identity measurement.
  edge_error(graph_->pose(static_cast<std::size_t>(reference)),
             graph_->pose(static_cast<std::size_t>(target)), Pose2(), &e, &ji, &jj);
  Eigen::Matrix<double, 3, 6> j;
  j << ji, jj;
  *covariance = j * joint * j.transpose();
  *covariance = 0.5 * (*covariance + covariance->transpose()).eval();
  return Status::ok();
}

Status chain_covariance(const PoseGraph& graph, std::int32_t reference, std::int32_t target,
                        Eigen::Matrix3d* covariance) {
  if (!valid_node(graph, reference) || !valid_node(graph, target) || reference > target) {
    return Status::error("chain_covariance: need 0 <= reference <= target < node count, got " +
                         std::to_string(reference) + ", " + std::to_string(target));
  }
  Eigen::Matrix3d sigma = Eigen::Matrix3d::Zero();
  Pose2 delta;
  std::size_t cursor = 0;
  for (std::int32_t k = reference; k < target; ++k) {
    // The first odometry edge k -> k+1 after the previous one (wrapping once): edges are
    // appended in time order, so the whole chain is found in one pass over the edges.
    const PoseEdge* edge = nullptr;
    const std::size_t m_count = graph.edge_count();
    for (std::size_t step = 0; step < m_count && edge == nullptr; ++step) {
      const std::size_t m = (cursor + step) % m_count;
      const PoseEdge& candidate = graph.edge(m);
      if (candidate.from == k && candidate.to == k + 1 && candidate.kind == EdgeKind::odometry) {
        edge = &candidate;
        cursor = m;
      }
    }
    if (edge == nullptr) {
      return Status::error("chain_covariance: no odometry edge from node " + std::to_string(k) +
                           " to node " + std::to_string(k + 1));
    }
    const Pose2& z = edge->measurement;
    const Eigen::LLT<Eigen::Matrix3d> llt(edge->information);
    const Eigen::Matrix3d edge_covariance = llt.solve(Eigen::Matrix3d::Identity());
    const auto [cz, sz] = sae::cos_sin(z.yaw);
    Eigen::Matrix3d g;
    g << cz, -sz, 0.0, sz, cz, 0.0, 0.0, 0.0, 1.0;
    const auto [ca, sa] = sae::cos_sin(delta.yaw);
    Eigen::Matrix3d ja, jb;
    ja << 1.0, 0.0, -sa * z.x - ca * z.y,  //
        0.0, 1.0, ca * z.x - sa * z.y,     //
        0.0, 0.0, 1.0;
    jb << ca, -sa, 0.0, sa, ca, 0.0, 0.0, 0.0, 1.0;
    const Eigen::Matrix3d jbg = jb * g;
    sigma = (ja * sigma * ja.transpose() + jbg * edge_covariance * jbg.transpose()).eval();
    delta = delta.compose(z);
  }
  *covariance = 0.5 * (sigma + sigma.transpose());
  return Status::ok();
}

Status covariance_since_last_loop_closure(const PoseGraph& graph, std::int32_t target,
                                          std::int32_t* reference, Eigen::Matrix3d* covariance) {
  if (!valid_node(graph, target)) {
    return Status::error("covariance_since_last_loop_closure: node " + std::to_string(target) +
                         " is not in the graph");
  }
  std::int32_t latest = graph.anchor() <= target ? graph.anchor() : 0;
  for (std::size_t m = 0; m < graph.edge_count(); ++m) {
    const PoseEdge& e = graph.edge(m);
    if (e.kind != EdgeKind::loop_closure) continue;
    if (e.from <= target && e.from > latest) latest = e.from;
    if (e.to <= target && e.to > latest) latest = e.to;
  }
  *reference = latest;
  return chain_covariance(graph, latest, target, covariance);
}

}  // namespace sae::algos::slam
