#pragma once
// Synthetic SE(2) pose graphs with known ground truth for the SLAM tests and benchmark: a robot
// drives a rectangular loop repeatedly (1 m steps, 90 degree turns at the corners); odometry and
// loop closures are the true relative poses plus Gaussian noise from sae::Random. Also the graph
// copies and optimiser sizes the SLAM tests and benchmark share.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "algos/slam/optimizer.hpp"
#include "algos/slam/pose_graph.hpp"
#include "hal/support/random.hpp"

namespace sae::test {

struct SyntheticGraph {
  std::vector<Pose2> truth;
  algos::slam::PoseGraph graph;
};

struct SyntheticOptions {
  int nodes = 60;
  int side_steps = 5;        // steps per side of the rectangle
  double sigma_xy_m = 0.05;  // odometry and loop-closure noise
  double sigma_yaw_rad = 0.01;
  double heading_bias_rad = 0.0;  // added to every odometry rotation (drift)
  bool loop_closures = true;      // revisits of the same corner cell
  std::uint64_t seed = 7;
  std::size_t extra_edge_capacity = 8;
};

inline SyntheticGraph make_synthetic(const SyntheticOptions& o) {
  SyntheticGraph s;
  Pose2 pose;
  for (int k = 0; k < o.nodes; ++k) {
    s.truth.push_back(pose);
    const bool corner = (k + 1) % o.side_steps == 0;
    pose = pose.compose({1.0, 0.0, corner ? kPi / 2.0 : 0.0});
  }
  algos::slam::PoseGraphOptions go;
  go.max_nodes = static_cast<std::size_t>(o.nodes);
  go.max_edges = static_cast<std::size_t>(o.nodes) * 3 + o.extra_edge_capacity;
  s.graph.reserve(go);
  Random random(o.seed);
  const Eigen::Matrix3d information =
      Eigen::Vector3d(1.0 / (o.sigma_xy_m * o.sigma_xy_m), 1.0 / (o.sigma_xy_m * o.sigma_xy_m),
                      1.0 / (o.sigma_yaw_rad * o.sigma_yaw_rad))
          .asDiagonal();
  auto noisy = [&](const Pose2& z, double bias) {
    return Pose2{z.x + o.sigma_xy_m * random.normal(), z.y + o.sigma_xy_m * random.normal(),
                 wrap_angle(z.yaw + bias + o.sigma_yaw_rad * random.normal())};
  };
  std::vector<Pose2> odometry;
  for (int k = 0; k + 1 < o.nodes; ++k) {
    odometry.push_back(noisy(
        s.truth[static_cast<std::size_t>(k)].between(s.truth[static_cast<std::size_t>(k + 1)]),
        o.heading_bias_rad));
  }
  // Initial guess: the noisy odometry chained from the true start.
  Pose2 chained = s.truth[0];
  for (int k = 0; k < o.nodes; ++k) {
    if (k > 0) chained = chained.compose(odometry[static_cast<std::size_t>(k - 1)]);
    s.graph.add_node(chained, 1000000LL * k, 0, nullptr, k);
  }
  for (int k = 0; k + 1 < o.nodes; ++k) {
    s.graph.add_edge(k, k + 1, odometry[static_cast<std::size_t>(k)], information,
                     algos::slam::EdgeKind::odometry);
  }
  if (o.loop_closures) {
    for (int j = 0; j < o.nodes; ++j) {
      for (int i = 0; i + 2 < j; ++i) {
        const Pose2& a = s.truth[static_cast<std::size_t>(i)];
        const Pose2& b = s.truth[static_cast<std::size_t>(j)];
        if (distance(a.position(), b.position()) < 0.5) {
          s.graph.add_edge(i, j, noisy(a.between(b), 0.0), information,
                           algos::slam::EdgeKind::loop_closure);
          break;
        }
      }
    }
  }
  return s;
}

// `nodes` poses of the default loop with `sigma_yaw_rad` of heading noise.
inline SyntheticGraph heading_noise_loop(int nodes, double sigma_yaw_rad) {
  SyntheticOptions o;
  o.nodes = nodes;
  o.sigma_yaw_rad = sigma_yaw_rad;
  return make_synthetic(o);
}

inline double position_rmse(const algos::slam::PoseGraph& graph, const std::vector<Pose2>& truth) {
  double sum = 0.0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const double d = distance(graph.pose(i).position(), truth[i].position());
    sum += d * d;
  }
  return std::sqrt(sum / static_cast<double>(truth.size()));
}

// A copy of `graph` with room for `room` more nodes and edges: its first `nodes` nodes (all by
// default) and the edges between them.
inline algos::slam::PoseGraph copy_of(const algos::slam::PoseGraph& graph, std::size_t room = 0,
                                      std::size_t nodes = std::numeric_limits<std::size_t>::max()) {
  algos::slam::PoseGraph out;
  algos::slam::PoseGraphOptions o;
  o.max_nodes = graph.node_capacity() + room;
  o.max_edges = graph.edge_capacity() + room;
  out.reserve(o);
  nodes = std::min(nodes, graph.node_count());
  for (std::size_t i = 0; i < nodes; ++i) {
    const algos::slam::PoseNode& n = graph.node(i);
    out.add_node(n.pose, n.timestamp_ns, n.phase, nullptr, n.external_id);
  }
  for (std::size_t k = 0; k < graph.edge_count(); ++k) {
    const algos::slam::PoseEdge& e = graph.edge(k);
    if (static_cast<std::size_t>(std::max(e.from, e.to)) >= nodes) continue;
    out.add_edge(e.from, e.to, e.measurement, e.information, e.kind);
  }
  return out;
}

// An optimiser sized for every node and edge `graph` has room for.
inline algos::slam::OptimizerOptions options_for_capacity(const algos::slam::PoseGraph& graph) {
  algos::slam::OptimizerOptions o;
  o.max_nodes = graph.node_capacity();
  o.max_edges = graph.edge_capacity();
  return o;
}

// An optimiser sized for the nodes and edges `graph` holds now.
inline algos::slam::OptimizerOptions options_for_size(const algos::slam::PoseGraph& graph) {
  algos::slam::OptimizerOptions o;
  o.max_nodes = graph.node_count();
  o.max_edges = graph.edge_count();
  return o;
}

}  // namespace sae::test
