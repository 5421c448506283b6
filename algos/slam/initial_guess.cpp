// The start-up initial guesses of a pose graph: odometry chaining and rotation first. They
// allocate: load and relocalisation time only, never the tick.
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <vector>

#include "algos/slam/graph_connectivity.hpp"
#include "algos/slam/optimizer.hpp"
#include "hal/support/deterministic_math.hpp"

namespace sae::algos::slam {

using detail::disconnected_error;
using detail::node_name;

Status initialize_odometry(PoseGraph& graph) {
  const std::size_t n = graph.node_count();
  if (n == 0) return Status::ok();
  const auto anchor = static_cast<std::size_t>(graph.anchor());
  std::vector<char> reached(n, 0);
  std::vector<std::int32_t> chain_edge(n, -1);
  for (std::size_t k = 0; k < graph.edge_count(); ++k) {
    const PoseEdge& e = graph.edge(k);
    if (e.kind == EdgeKind::odometry && e.to == e.from + 1 &&
        chain_edge[static_cast<std::size_t>(e.to)] < 0) {
      chain_edge[static_cast<std::size_t>(e.to)] = static_cast<std::int32_t>(k);
    }
  }
  reached[anchor] = 1;
  for (std::size_t k = anchor + 1; k < n; ++k) {
    if (chain_edge[k] < 0 || !reached[k - 1]) continue;
    graph.set_pose(k, graph.pose(k - 1).compose(
                          graph.edge(static_cast<std::size_t>(chain_edge[k])).measurement));
    reached[k] = 1;
  }
  for (std::size_t k = anchor; k-- > 0;) {
    if (chain_edge[k + 1] < 0 || !reached[k + 1]) continue;
    graph.set_pose(
        k, graph.pose(k + 1).compose(
               graph.edge(static_cast<std::size_t>(chain_edge[k + 1])).measurement.inverse()));
    reached[k] = 1;
  }
  // Breadth-first search over all edges for nodes the chain did not reach.
  std::vector<std::int32_t> start(n + 1, 0), incident(2 * graph.edge_count());
  for (std::size_t k = 0; k < graph.edge_count(); ++k) {
    ++start[static_cast<std::size_t>(graph.edge(k).from) + 1];
    ++start[static_cast<std::size_t>(graph.edge(k).to) + 1];
  }
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<std::int32_t> fill(start.begin(), start.end() - 1);
  for (std::size_t k = 0; k < graph.edge_count(); ++k) {
    incident[static_cast<std::size_t>(fill[static_cast<std::size_t>(graph.edge(k).from)]++)] =
        static_cast<std::int32_t>(k);
    incident[static_cast<std::size_t>(fill[static_cast<std::size_t>(graph.edge(k).to)]++)] =
        static_cast<std::int32_t>(k);
  }
  std::vector<std::int32_t> queue;
  queue.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (reached[i]) queue.push_back(static_cast<std::int32_t>(i));
  }
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const auto u = static_cast<std::size_t>(queue[head]);
    for (std::int32_t p = start[u]; p < start[u + 1]; ++p) {
      const PoseEdge& e =
          graph.edge(static_cast<std::size_t>(incident[static_cast<std::size_t>(p)]));
      const bool forward = static_cast<std::size_t>(e.from) == u;
      const auto v = static_cast<std::size_t>(forward ? e.to : e.from);
      if (reached[v]) continue;
      graph.set_pose(v, graph.pose(u).compose(forward ? e.measurement : e.measurement.inverse()));
      reached[v] = 1;
      queue.push_back(static_cast<std::int32_t>(v));
    }
  }
  if (queue.size() != n) {
    std::int32_t unreached = -1;
    const std::size_t components = connected_components(graph, &unreached);
    return disconnected_error(graph, components, unreached);
  }
  return Status::ok();
}

Status initialize_rotation_first(PoseGraph& graph) {
  const std::size_t n = graph.node_count();
  if (n <= 1) return Status::ok();
  std::int32_t unreached = -1;
  const std::size_t components = connected_components(graph, &unreached);
  if (components > 1) return disconnected_error(graph, components, unreached);
  const std::int32_t anchor = graph.anchor();
  auto block = [anchor](std::int32_t node) {
    return node == anchor ? -1 : (node < anchor ? node : node - 1);
  };
  const auto unknowns = static_cast<int>(2 * (n - 1));
  using Triplet = Eigen::Triplet<double>;
  std::vector<Triplet> triplets;
  triplets.reserve(8 * graph.edge_count() + 2);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(unknowns);
  auto add2 = [&triplets](int row_block, int col_block, const Eigen::Matrix2d& m) {
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 2; ++c) {
        if (m(r, c) != 0.0) triplets.emplace_back(2 * row_block + r, 2 * col_block + c, m(r, c));
      }
    }
  };
  // Rotations: residual r_j - Rz r_i with r = (cos, sin), weight Omega_thth.
  const Pose2 anchor_pose = graph.pose(static_cast<std::size_t>(anchor));
  const Eigen::Vector2d r_anchor(sae::cos(anchor_pose.yaw), sae::sin(anchor_pose.yaw));
  for (std::size_t k = 0; k < graph.edge_count(); ++k) {
    const PoseEdge& e = graph.edge(k);
    const double kappa = e.information(2, 2);
    Eigen::Matrix2d rz;
    rz << sae::cos(e.measurement.yaw), -sae::sin(e.measurement.yaw), sae::sin(e.measurement.yaw),
        sae::cos(e.measurement.yaw);
    const int bi = block(e.from), bj = block(e.to);
    const Eigen::Matrix2d identity = kappa * Eigen::Matrix2d::Identity();
    if (bi >= 0) add2(bi, bi, identity);
    if (bj >= 0) add2(bj, bj, identity);
    if (bi >= 0 && bj >= 0) {
      add2(bi, bj, -kappa * rz.transpose());
      add2(bj, bi, -kappa * rz);
    } else if (bi < 0) {
      rhs.segment<2>(2 * bj) += kappa * rz * r_anchor;
    } else {
      rhs.segment<2>(2 * bi) += kappa * rz.transpose() * r_anchor;
    }
  }
  Eigen::SparseMatrix<double> a(unknowns, unknowns);
  a.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::AMDOrdering<int>> solver;
  solver.compute(a);
  if (solver.info() != Eigen::Success) {
    return Status::error("rotation initialisation: the rotation system is singular");
  }
  const Eigen::VectorXd rotations = solver.solve(rhs);
  std::vector<double> yaw(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int b = block(static_cast<std::int32_t>(i));
    if (b < 0) {
      yaw[i] = anchor_pose.yaw;
    } else {
      const double c = rotations(2 * b), s = rotations(2 * b + 1);
      yaw[i] = (c == 0.0 && s == 0.0) ? 0.0 : sae::atan2(s, c);
    }
    if (!std::isfinite(yaw[i])) {
      return Status::error("rotation initialisation: non-finite rotation for " +
                           node_name(graph, static_cast<std::int32_t>(i)));
    }
  }
  // Translations with the rotations fixed: e_t = M (tj - ti) - Rz^T tz, M = (Ri Rz)^T.
  triplets.clear();
  rhs.setZero();
  const Eigen::Vector2d t_anchor(anchor_pose.x, anchor_pose.y);
  for (std::size_t k = 0; k < graph.edge_count(); ++k) {
    const PoseEdge& e = graph.edge(k);
    const double a_yaw = yaw[static_cast<std::size_t>(e.from)] + e.measurement.yaw;
    Eigen::Matrix2d m;
    m << sae::cos(a_yaw), sae::sin(a_yaw), -sae::sin(a_yaw), sae::cos(a_yaw);
    const auto [cz, sz] = sae::cos_sin(e.measurement.yaw);
    const Eigen::Vector2d c0(-(cz * e.measurement.x + sz * e.measurement.y),
                             -(-sz * e.measurement.x + cz * e.measurement.y));
    const Eigen::Matrix2d w = e.information.topLeftCorner<2, 2>();
    const Eigen::Matrix2d mtw = m.transpose() * w;
    const Eigen::Matrix2d h = mtw * m;
    const int bi = block(e.from), bj = block(e.to);
    if (bi >= 0) add2(bi, bi, h);
    if (bj >= 0) add2(bj, bj, h);
    if (bi >= 0 && bj >= 0) {
      add2(bi, bj, -h);
      add2(bj, bi, -h);
      rhs.segment<2>(2 * bi) += mtw * c0;
      rhs.segment<2>(2 * bj) -= mtw * c0;
    } else if (bi < 0) {
      rhs.segment<2>(2 * bj) -= mtw * (c0 - m * t_anchor);
    } else {
      rhs.segment<2>(2 * bi) += mtw * (c0 + m * t_anchor);
    }
  }
  a.setZero();
  a.setFromTriplets(triplets.begin(), triplets.end());
  solver.compute(a);
  if (solver.info() != Eigen::Success) {
    return Status::error("rotation initialisation: the translation system is singular");
  }
  const Eigen::VectorXd translations = solver.solve(rhs);
  for (std::size_t i = 0; i < n; ++i) {
    const int b = block(static_cast<std::int32_t>(i));
    if (b < 0) continue;
    const Pose2 p{translations(2 * b), translations(2 * b + 1), wrap_angle(yaw[i])};
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
      return Status::error("rotation initialisation: non-finite translation for " +
                           node_name(graph, static_cast<std::int32_t>(i)));
    }
    graph.set_pose(i, p);
  }
  return Status::ok();
}

}  // namespace sae::algos::slam
