#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "algos/slam/pose_graph.hpp"

using namespace sae;
using namespace sae::algos::slam;

TEST_CASE("pose graph: capacities are reserved up front and reaching them is a status") {
  PoseGraphOptions options;
  CHECK(options.max_nodes == 8192);
  CHECK(options.max_edges == 32768);
  options.max_nodes = 3;
  options.max_edges = 2;
  CHECK(PoseGraph::bytes_required(options) == 3 * sizeof(PoseNode) + 2 * sizeof(PoseEdge));
  PoseGraph graph;
  CHECK(graph.add_node({}, 0, 0) == GraphStatus::not_reserved);
  REQUIRE(graph.reserve(options));
  std::int32_t index = -1;
  for (int k = 0; k < 3; ++k) {
    REQUIRE(graph.add_node({1.0 * k, 0.0, 0.0}, 100 * k, 2, &index, 10 + k) == GraphStatus::ok);
    CHECK(index == k);
  }
  CHECK(graph.add_node({}, 0, 0, &index) == GraphStatus::nodes_full);
  CHECK(index == 2);
  CHECK(graph.node_count() == 3);
  CHECK(graph.node(1).timestamp_ns == 100);
  CHECK(graph.node(1).phase == 2);
  CHECK(graph.node(1).external_id == 11);
  const Eigen::Matrix3d info = Eigen::Matrix3d::Identity();
  CHECK(graph.add_edge(0, 1, {1, 0, 0}, info, EdgeKind::odometry) == GraphStatus::ok);
  CHECK(graph.add_edge(0, 2, {2, 0, 0}, info, EdgeKind::loop_closure) == GraphStatus::ok);
  CHECK(graph.add_edge(1, 2, {1, 0, 0}, info, EdgeKind::odometry) == GraphStatus::edges_full);
  CHECK(graph.edge_count() == 2);
  CHECK(graph.edge(1).kind == EdgeKind::loop_closure);
  CHECK(graph.loop_closure_count() == 1);
}

TEST_CASE("pose graph: bad edges are refused with a specific status") {
  PoseGraph graph;
  REQUIRE(graph.reserve({}));
  REQUIRE(graph.add_node({}, 0, 0) == GraphStatus::ok);
  REQUIRE(graph.add_node({1, 0, 0}, 0, 0) == GraphStatus::ok);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  CHECK(graph.add_node({nan, 0, 0}, 0, 0) == GraphStatus::non_finite);
  CHECK(graph.add_node({0, inf, 0}, 0, 0) == GraphStatus::non_finite);
  Eigen::Matrix3d info = Eigen::Matrix3d::Identity();
  CHECK(graph.add_edge(0, 2, {}, info, EdgeKind::odometry) == GraphStatus::missing_node);
  CHECK(graph.add_edge(-1, 1, {}, info, EdgeKind::odometry) == GraphStatus::missing_node);
  CHECK(graph.add_edge(1, 1, {}, info, EdgeKind::odometry) == GraphStatus::self_loop);
  CHECK(graph.add_edge(0, 1, {nan, 0, 0}, info, EdgeKind::odometry) == GraphStatus::non_finite);
  info(1, 1) = inf;
  CHECK(graph.add_edge(0, 1, {}, info, EdgeKind::odometry) == GraphStatus::non_finite);
  info = Eigen::Matrix3d::Identity();
  info(2, 2) = 0.0;  // semi-definite
  CHECK(graph.add_edge(0, 1, {}, info, EdgeKind::odometry) == GraphStatus::not_positive_definite);
  info = Eigen::Matrix3d::Identity();
  info(0, 1) = info(1, 0) = 2.0;  // indefinite: eigenvalues -1, 3, 1
  CHECK(graph.add_edge(0, 1, {}, info, EdgeKind::odometry) == GraphStatus::not_positive_definite);
  info = Eigen::Matrix3d::Identity();
  info(0, 1) = 0.5;  // asymmetric
  CHECK(graph.add_edge(0, 1, {}, info, EdgeKind::odometry) == GraphStatus::not_positive_definite);
  CHECK(graph.edge_count() == 0);
  CHECK(graph.set_anchor(5) == GraphStatus::missing_node);
  CHECK(graph.set_anchor(1) == GraphStatus::ok);
  CHECK(graph.anchor() == 1);
}

TEST_CASE("pose graph: options validation names the field") {
  PoseGraphOptions options;
  options.max_nodes = 0;
  const Status s = options.validate();
  REQUIRE_FALSE(s);
  CHECK(s.message().find("max_nodes=0") != std::string::npos);
  PoseGraph graph;
  CHECK_FALSE(graph.reserve(options));
}
