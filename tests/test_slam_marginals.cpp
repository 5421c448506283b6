#include <Eigen/LU>
#include <catch2/catch.hpp>

#include "algos/slam/marginals.hpp"
#include "tests/test_slam_synthetic.hpp"

using namespace sae;
using namespace sae::algos::slam;

namespace {

// Straight chain 0 -> 1 -> 2 -> 3 along +x, 1 m per edge, edge covariance diag(sx2, sy2, st2).
PoseGraph straight_chain(double sx2, double sy2, double st2) {
  PoseGraph graph;
  graph.reserve({});
  for (int k = 0; k < 4; ++k) graph.add_node({1.0 * k, 0.0, 0.0}, 0, 0);
  const Eigen::Matrix3d info = Eigen::Vector3d(1 / sx2, 1 / sy2, 1 / st2).asDiagonal();
  for (int k = 0; k < 3; ++k) graph.add_edge(k, k + 1, {1.0, 0.0, 0.0}, info, EdgeKind::odometry);
  return graph;
}

}  // namespace

TEST_CASE("marginals: pure odometry chain, worked out by hand") {
  const double sx2 = 0.01, sy2 = 0.02, st2 = 0.003;
  PoseGraph graph = straight_chain(sx2, sy2, st2);
  // Node 3 relative to node 0: three edges. A heading error on edge k (from node k-1 to k)
  // swings the remaining 3 - k metres sideways: var y = 3 sy2 + (2^2 + 1^2 + 0^2) st2,
  // cov(y, theta) = (2 + 1 + 0) st2, var theta = 3 st2, x uncorrelated.
  Eigen::Matrix3d expected_03;
  expected_03 << 3 * sx2, 0, 0, 0, 3 * sy2 + 5 * st2, 3 * st2, 0, 3 * st2, 3 * st2;
  // Node 3 relative to node 1: two edges: var y = 2 sy2 + 1 st2, cov = 1 st2, var theta 2 st2.
  Eigen::Matrix3d expected_13;
  expected_13 << 2 * sx2, 0, 0, 0, 2 * sy2 + st2, st2, 0, st2, 2 * st2;

  Eigen::Matrix3d chain;
  REQUIRE(chain_covariance(graph, 0, 3, &chain));
  CHECK((chain - expected_03).cwiseAbs().maxCoeff() < 1e-15);
  REQUIRE(chain_covariance(graph, 1, 3, &chain));
  CHECK((chain - expected_13).cwiseAbs().maxCoeff() < 1e-15);

  OptimizerOptions o = test::options_for_capacity(graph);
  Optimizer optimizer;
  REQUIRE(optimizer.reserve(o));
  Marginals marginals;
  REQUIRE(marginals.factorize(graph, optimizer));
  Eigen::Matrix3d exact;
  REQUIRE(marginals.relative_covariance(0, 3, &exact));  // the anchor: absolute marginal
  CHECK((exact - expected_03).cwiseAbs().maxCoeff() < 1e-12);
  REQUIRE(marginals.relative_covariance(1, 3, &exact));  // joint 6x6 marginal through between()
  CHECK((exact - expected_13).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(marginals.solves() == 3 + 6);
  CHECK_FALSE(marginals.relative_covariance(0, 9, &exact));
  CHECK_FALSE(chain_covariance(graph, 3, 1, &exact));
}

TEST_CASE("marginals: a loop closure shrinks the exact covariance below the chain estimate") {
  test::SyntheticOptions so;
  so.nodes = 41;
  so.loop_closures = false;
  test::SyntheticGraph s = test::make_synthetic(so);
  OptimizerOptions o = test::options_for_capacity(s.graph);
  Optimizer optimizer;
  REQUIRE(optimizer.reserve(o));
  REQUIRE(optimizer.optimize(s.graph, 50).state == OptimizerState::converged);
  Marginals marginals;
  REQUIRE(marginals.factorize(s.graph, optimizer));
  Eigen::Matrix3d exact, chain;
  REQUIRE(marginals.relative_covariance(5, 35, &exact));
  REQUIRE(chain_covariance(s.graph, 5, 35, &chain));
  // Chain only: both agree (linearised at the chained optimum).
  CHECK((exact - chain).cwiseAbs().maxCoeff() < 1e-9 * chain.cwiseAbs().maxCoeff());
  // Close the loop 0 -> 40 (same corner): the exact uncertainty of 40 relative to 0 collapses to
  // about the loop-closure covariance, the chain estimate does not change.
  REQUIRE(s.graph.add_edge(0, 40, s.truth[0].between(s.truth[40]), s.graph.edge(0).information,
                           EdgeKind::loop_closure) == GraphStatus::ok);
  REQUIRE(optimizer.optimize(s.graph, 50).state == OptimizerState::converged);
  REQUIRE(marginals.factorize(s.graph, optimizer));
  REQUIRE(marginals.relative_covariance(0, 40, &exact));
  REQUIRE(chain_covariance(s.graph, 0, 40, &chain));
  const Eigen::Matrix3d loop_covariance = s.graph.edge(0).information.inverse();
  CHECK(exact.trace() < loop_covariance.trace());
  CHECK(exact.trace() < 0.05 * chain.trace());
  std::int32_t reference = -1;
  REQUIRE(covariance_since_last_loop_closure(s.graph, 40, &reference, &chain));
  CHECK(reference == 40);
  CHECK(chain.cwiseAbs().maxCoeff() == 0.0);
  REQUIRE(covariance_since_last_loop_closure(s.graph, 39, &reference, &chain));
  CHECK(reference == 0);
}
