#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "algos/slam/optimizer.hpp"
#include "algos/slam/restarting_optimizer.hpp"
#include "tests/test_slam_synthetic.hpp"

using namespace sae;
using namespace sae::algos::slam;

TEST_CASE("edge error: g2o convention worked out by hand") {
  // X1 = (1, 0, 0) seen from X0 = identity, measured Z = (1.1, 0, 0.1):
  // Z^-1 X1 = (R(-0.1) (1, 0) - R(-0.1) (1.1, 0), -0.1) = (-0.1 cos 0.1, 0.1 sin 0.1, -0.1).
  Eigen::Vector3d e;
  edge_error({0, 0, 0}, {1, 0, 0}, {1.1, 0, 0.1}, &e, nullptr, nullptr);
  CHECK(e(0) == Approx(-0.1 * std::cos(0.1)).epsilon(1e-12));
  CHECK(e(1) == Approx(0.1 * std::sin(0.1)).epsilon(1e-12));
  CHECK(e(2) == Approx(-0.1).epsilon(1e-12));
  PoseGraph graph;
  REQUIRE(graph.reserve({}));
  graph.add_node({0, 0, 0}, 0, 0);
  graph.add_node({1, 0, 0}, 0, 0);
  graph.add_edge(0, 1, {1.1, 0, 0.1}, Eigen::Vector3d(1, 2, 3).asDiagonal(), EdgeKind::odometry);
  const double c = std::cos(0.1), s = std::sin(0.1);
  CHECK(chi2(graph) == Approx(0.01 * c * c + 2 * 0.01 * s * s + 3 * 0.01).epsilon(1e-12));
  // The angle error wraps: 3.1 - (-3.1) - 0 = 6.2 rad is -0.0832 rad.
  edge_error({0, 0, -3.1}, {0, 0, 3.1}, {0, 0, 0}, &e, nullptr, nullptr);
  CHECK(e(2) == Approx(6.2 - 2 * kPi).epsilon(1e-12));
}

TEST_CASE("edge error: analytic Jacobians match central differences") {
  Random random(3);
  for (int trial = 0; trial < 50; ++trial) {
    const Pose2 xi{random.uniform(-5, 5), random.uniform(-5, 5), random.uniform(-3, 3)};
    const Pose2 xj{random.uniform(-5, 5), random.uniform(-5, 5), random.uniform(-3, 3)};
    const Pose2 z{random.uniform(-2, 2), random.uniform(-2, 2), random.uniform(-1, 1)};
    Eigen::Vector3d e;
    Eigen::Matrix3d ji, jj;
    edge_error(xi, xj, z, &e, &ji, &jj);
    const double h = 1e-6;
    for (int c = 0; c < 3; ++c) {
      for (int which = 0; which < 2; ++which) {
        Pose2 plus = which == 0 ? xi : xj, minus = plus;
        double* p = c == 0 ? &plus.x : (c == 1 ? &plus.y : &plus.yaw);
        double* m = c == 0 ? &minus.x : (c == 1 ? &minus.y : &minus.yaw);
        *p += h;
        *m -= h;
        Eigen::Vector3d ep, em;
        edge_error(which == 0 ? plus : xi, which == 0 ? xj : plus, z, &ep, nullptr, nullptr);
        edge_error(which == 0 ? minus : xi, which == 0 ? xj : minus, z, &em, nullptr, nullptr);
        Eigen::Vector3d numeric = (ep - em) / (2 * h);
        numeric(2) = wrap_angle(ep(2) - em(2)) / (2 * h);
        const Eigen::Vector3d analytic = which == 0 ? ji.col(c) : jj.col(c);
        CHECK((numeric - analytic).cwiseAbs().maxCoeff() < 1e-6);
      }
    }
  }
}

TEST_CASE("robust kernels: rho and weight by hand") {
  OptimizerOptions o;
  o.huber_delta = 2.0;
  o.cauchy_scale = 1.0;
  o.dcs_phi = 1.0;
  double rho = 0, w = 0;
  robust_rho(RobustKernel::none, o, 9.0, &rho, &w);
  CHECK(rho == 9.0);
  CHECK(w == 1.0);
  robust_rho(RobustKernel::huber, o, 3.0, &rho, &w);  // inside: quadratic
  CHECK(rho == 3.0);
  robust_rho(RobustKernel::huber, o, 9.0, &rho, &w);  // 2 * 2 * 3 - 4
  CHECK(rho == Approx(8.0));
  CHECK(w == Approx(2.0 / 3.0));
  robust_rho(RobustKernel::cauchy, o, 3.0, &rho, &w);
  CHECK(rho == Approx(std::log(4.0)));
  CHECK(w == Approx(0.25));
  robust_rho(RobustKernel::dcs, o, 0.5, &rho, &w);  // below phi: unchanged
  CHECK(rho == 0.5);
  robust_rho(RobustKernel::dcs, o, 3.0, &rho, &w);  // scale = 2/(1+3) = 0.5, weight 0.25
  CHECK(rho == Approx(1.0 * (9.0 - 1.0) / 4.0));
  CHECK(w == Approx(0.25));
}

TEST_CASE("optimiser: a noise-free graph is recovered exactly from a perturbed start") {
  test::SyntheticOptions so;
  so.sigma_xy_m = 1e-3;  // only used for the information; the noise itself is scaled to zero:
  test::SyntheticGraph s = test::make_synthetic(so);
  // Replace every measurement by the truth.
  PoseGraph exact;
  PoseGraphOptions go;
  go.max_nodes = s.graph.node_capacity();
  go.max_edges = s.graph.edge_capacity();
  REQUIRE(exact.reserve(go));
  Random random(11);
  for (std::size_t i = 0; i < s.truth.size(); ++i) {
    const Pose2 t = s.truth[i];
    const Pose2 start = i == 0 ? t
                               : Pose2{t.x + 0.2 * random.normal(), t.y + 0.2 * random.normal(),
                                       t.yaw + 0.1 * random.normal()};
    REQUIRE(exact.add_node(start, 0, 0) == GraphStatus::ok);
  }
  for (std::size_t k = 0; k < s.graph.edge_count(); ++k) {
    const PoseEdge& e = s.graph.edge(k);
    const Pose2 z =
        s.truth[static_cast<std::size_t>(e.from)].between(s.truth[static_cast<std::size_t>(e.to)]);
    REQUIRE(exact.add_edge(e.from, e.to, z, e.information, e.kind) == GraphStatus::ok);
  }
  for (Algorithm algorithm : {Algorithm::gauss_newton, Algorithm::levenberg_marquardt}) {
    PoseGraph g = test::copy_of(exact);
    OptimizerOptions o = test::options_for_capacity(g);
    o.algorithm = algorithm;
    Optimizer optimizer;
    REQUIRE(optimizer.reserve(o));
    const OptimizeSummary summary = optimizer.optimize(g, 50);
    CHECK(summary.state == OptimizerState::converged);
    CHECK(summary.cost_initial > 1e3);
    CHECK(summary.cost_final < 1e-12);
    for (std::size_t i = 0; i < s.truth.size(); ++i) {
      CHECK(std::abs(g.pose(i).x - s.truth[i].x) < 1e-8);
      CHECK(std::abs(g.pose(i).y - s.truth[i].y) < 1e-8);
      CHECK(std::abs(wrap_angle(g.pose(i).yaw - s.truth[i].yaw)) < 1e-8);
    }
  }
}

TEST_CASE("optimiser: anytime slices give bit-identical results to one full run") {
  test::SyntheticGraph s = test::heading_noise_loop(80, 0.03);
  PoseGraph full = test::copy_of(s.graph), sliced = test::copy_of(s.graph);
  Optimizer a, b;
  REQUIRE(a.reserve(test::options_for_capacity(full)));
  REQUIRE(b.reserve(test::options_for_capacity(sliced)));
  const OptimizeSummary summary = a.optimize(full, 100);
  REQUIRE(summary.state == OptimizerState::converged);
  CHECK(summary.iterations >= 3);
  int calls = 0;
  StepReport r;
  do {
    r = b.step(sliced, 1);
    CHECK(r.factorizations <= 1);
    ++calls;
  } while (r.state == OptimizerState::running && calls < 1000);
  CHECK(r.state == OptimizerState::converged);
  CHECK(calls >= summary.factorizations);
  for (std::size_t i = 0; i < full.node_count(); ++i) {
    CHECK(full.pose(i).x == sliced.pose(i).x);
    CHECK(full.pose(i).y == sliced.pose(i).y);
    CHECK(full.pose(i).yaw == sliced.pose(i).yaw);
  }
  // A converged optimiser spends no work until the graph changes.
  CHECK(b.step(sliced, 5).factorizations == 0);
  CHECK(b.analyze_count() == 1);
  // A pose moved by the caller is picked up by the next step (the graph is the source of truth).
  const Pose2 optimum = sliced.pose(30);
  sliced.set_pose(30, {optimum.x + 1.0, optimum.y, optimum.yaw});
  const StepReport resumed = b.step(sliced, 20);
  CHECK(resumed.factorizations >= 1);
  CHECK(resumed.state == OptimizerState::converged);
  CHECK(std::abs(sliced.pose(30).x - optimum.x) < 1e-6);
}

TEST_CASE(
    "optimiser: warm start after a new loop closure, symbolic analysis reused when possible") {
  test::SyntheticOptions so;
  so.nodes = 60;
  so.loop_closures = false;
  so.heading_bias_rad = 0.01;
  test::SyntheticGraph s = test::make_synthetic(so);
  Optimizer optimizer;
  REQUIRE(optimizer.reserve(test::options_for_capacity(s.graph)));
  REQUIRE(optimizer.optimize(s.graph, 50).state == OptimizerState::converged);
  // Odometry only: the optimum is the chained odometry, chi2 = 0.
  CHECK(optimizer.cost() < 1e-12);
  const int analyses = optimizer.analyze_count();
  const double drift_before = test::position_rmse(s.graph, s.truth);
  // A second edge between already linked keyframes keeps the block pattern.
  const Eigen::Matrix3d info = s.graph.edge(0).information;
  REQUIRE(s.graph.add_edge(4, 5, s.graph.edge(4).measurement, info, EdgeKind::odometry) ==
          GraphStatus::ok);
  optimizer.step(s.graph, 1);
  CHECK_FALSE(optimizer.pattern_reanalyzed_last_prepare());
  CHECK(optimizer.analyze_count() == analyses);
  // A true loop closure 1 -> 41 (one lap of the 5 x 5 square is 20 steps): a new block pair,
  // so a new analysis; the estimate moves towards the truth.
  REQUIRE(distance(s.truth[1].position(), s.truth[41].position()) < 1e-9);
  REQUIRE(s.graph.add_edge(1, 41, s.truth[1].between(s.truth[41]), info, EdgeKind::loop_closure) ==
          GraphStatus::ok);
  StepReport r;
  int calls = 0;
  do {
    r = optimizer.step(s.graph, 2);
    CHECK(r.factorizations <= 2);
    ++calls;
  } while (r.state == OptimizerState::running && calls < 100);
  CHECK(r.state == OptimizerState::converged);
  CHECK(optimizer.analyze_count() == analyses + 1);
  CHECK(test::position_rmse(s.graph, s.truth) < 0.5 * drift_before);
  // Same result as optimising the extended graph from scratch (odometry start).
  PoseGraph fresh = test::copy_of(s.graph);
  REQUIRE(initialize_odometry(fresh));
  Optimizer other;
  REQUIRE(other.reserve(test::options_for_capacity(fresh)));
  REQUIRE(other.optimize(fresh, 100).state == OptimizerState::converged);
  CHECK(chi2(fresh) == Approx(chi2(s.graph)).epsilon(1e-8));
}

TEST_CASE("optimiser: a grossly wrong loop closure is neutralised by DCS and Cauchy") {
  test::SyntheticOptions so;
  so.nodes = 60;
  so.extra_edge_capacity = 4;
  test::SyntheticGraph s = test::make_synthetic(so);
  PoseGraph clean = test::copy_of(s.graph);
  // The false closure claims that node 12 (at (2, 5)... a far corner) is at node 47's place.
  const int i = 12, j = 47;
  REQUIRE(distance(s.truth[i].position(), s.truth[j].position()) > 3.0);
  REQUIRE(s.graph.add_edge(i, j, {0.0, 0.0, 0.0}, s.graph.edge(0).information,
                           EdgeKind::loop_closure) == GraphStatus::ok);
  auto solve = [](PoseGraph g, RobustKernel kernel) {
    OptimizerOptions o = test::options_for_capacity(g);
    o.robust_kernel = kernel;
    Optimizer optimizer;
    optimizer.reserve(o);
    const OptimizeSummary summary = optimizer.optimize(g, 200);
    CHECK(summary.state == OptimizerState::converged);
    return g;
  };
  const PoseGraph reference = solve(clean, RobustKernel::none);
  const double rmse_clean = test::position_rmse(reference, s.truth);
  const double rmse_plain =
      test::position_rmse(solve(test::copy_of(s.graph), RobustKernel::none), s.truth);
  const double rmse_dcs =
      test::position_rmse(solve(test::copy_of(s.graph), RobustKernel::dcs), s.truth);
  const double rmse_cauchy =
      test::position_rmse(solve(test::copy_of(s.graph), RobustKernel::cauchy), s.truth);
  WARN("rmse clean " << rmse_clean << " plain " << rmse_plain << " dcs " << rmse_dcs << " cauchy "
                     << rmse_cauchy);
  CHECK(rmse_clean < 0.1);
  CHECK(rmse_plain > 0.5);
  CHECK(rmse_dcs < rmse_clean + 0.02);
  CHECK(rmse_cauchy < rmse_clean + 0.02);
}

namespace {
// 100 poses round a square with 8 rad of heading drift in all (0.08 rad a step, seed 5): the start
// the rotation-first tests and the restart tests share.
test::SyntheticGraph drifting_lap() {
  test::SyntheticOptions so;
  so.nodes = 100;
  so.side_steps = 10;
  so.sigma_yaw_rad = 0.05;
  so.heading_bias_rad = 0.08;
  so.seed = 5;
  return test::make_synthetic(so);
}
}  // namespace

TEST_CASE("initial guesses: rotation-first reaches the optimum where GN from odometry does not") {
  test::SyntheticGraph s = drifting_lap();
  PoseGraph from_odometry = test::copy_of(s.graph), from_rotation = test::copy_of(s.graph);
  REQUIRE(initialize_odometry(from_odometry));
  REQUIRE(initialize_rotation_first(from_rotation));
  auto run = [](PoseGraph& g, Algorithm algorithm) {
    OptimizerOptions o = test::options_for_capacity(g);
    o.algorithm = algorithm;
    Optimizer optimizer;
    optimizer.reserve(o);
    optimizer.optimize(g, 100);
    return chi2(g);
  };
  // 3 m - 3 n: the expected chi2 of a consistent graph at its optimum (the heading bias adds a
  // systematic part, hence the factor 3 below).
  const double expected = 3.0 * static_cast<double>(s.graph.edge_count()) -
                          3.0 * static_cast<double>(s.graph.node_count() - 1);
  const double chi2_odometry_gn = run(from_odometry, Algorithm::gauss_newton);
  const double chi2_rotation_gn = run(from_rotation, Algorithm::gauss_newton);
  WARN("chi2 GN from odometry " << chi2_odometry_gn << ", from rotation-first " << chi2_rotation_gn
                                << ", 3m-3n " << expected);
  CHECK(chi2_rotation_gn < 3.0 * expected);
  CHECK(chi2_odometry_gn > 10.0 * chi2_rotation_gn);
}

TEST_CASE("optimiser: refuses disconnected graphs and graphs beyond its capacity") {
  PoseGraph graph;
  REQUIRE(graph.reserve({}));
  for (int k = 0; k < 4; ++k) graph.add_node({1.0 * k, 0, 0}, 0, 0, nullptr, 100 + k);
  const Eigen::Matrix3d info = Eigen::Matrix3d::Identity();
  graph.add_edge(0, 1, {1, 0, 0}, info, EdgeKind::odometry);
  graph.add_edge(2, 3, {1, 0, 0}, info, EdgeKind::odometry);
  Optimizer optimizer;
  OptimizerOptions o;
  o.max_nodes = 16;
  o.max_edges = 16;
  REQUIRE(optimizer.reserve(o));
  const Status s = optimizer.prepare(graph);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("disconnected") != std::string::npos);
  CHECK(s.message().find("node index 2 (id 102)") != std::string::npos);
  CHECK(optimizer.step(graph, 3).state == OptimizerState::invalid_graph);
  CHECK_FALSE(initialize_rotation_first(graph));
  CHECK_FALSE(initialize_odometry(graph));
  std::int32_t unreached = -1;
  CHECK(connected_components(graph, &unreached) == 2);
  CHECK(unreached == 2);
  graph.add_edge(1, 2, {1, 0, 0}, info, EdgeKind::odometry);
  CHECK(optimizer.prepare(graph));
  o.max_nodes = 3;
  REQUIRE(optimizer.reserve(o));
  const Status too_big = optimizer.prepare(graph);
  REQUIRE_FALSE(too_big);
  CHECK(too_big.message().find("capacity") != std::string::npos);
  OptimizerOptions bad;
  bad.dcs_phi = -1.0;
  const Status invalid = bad.validate();
  REQUIRE_FALSE(invalid);
  CHECK(invalid.message().find("dcs_phi") != std::string::npos);
}

TEST_CASE("optimiser: same inputs give bit-identical outputs") {
  test::SyntheticOptions so;
  so.nodes = 70;
  test::SyntheticGraph s1 = test::make_synthetic(so);
  test::SyntheticGraph s2 = test::make_synthetic(so);
  for (auto* g : {&s1.graph, &s2.graph}) {
    OptimizerOptions o = test::options_for_capacity(*g);
    o.robust_kernel = RobustKernel::dcs;
    Optimizer optimizer;
    REQUIRE(optimizer.reserve(o));
    optimizer.optimize(*g, 100);
  }
  for (std::size_t i = 0; i < s1.graph.node_count(); ++i) {
    CHECK(s1.graph.pose(i).x == s2.graph.pose(i).x);
    CHECK(s1.graph.pose(i).yaw == s2.graph.pose(i).yaw);
  }
}

TEST_CASE("optimiser: degenerate sizes and a non-zero anchor") {
  PoseGraph graph;
  REQUIRE(graph.reserve({}));
  graph.add_node({1, 2, 0.5}, 0, 0);
  Optimizer optimizer;
  OptimizerOptions o;
  o.max_nodes = 8;
  o.max_edges = 8;
  REQUIRE(optimizer.reserve(o));
  const OptimizeSummary single = optimizer.optimize(graph, 10);
  CHECK(single.state == OptimizerState::converged);
  CHECK(single.cost_final == 0.0);
  CHECK(graph.pose(0).x == 1.0);
  // Anchor at node 1: node 0 moves to satisfy the edge, node 1 stays.
  graph.add_node({5, 5, 0}, 0, 0);
  graph.add_edge(0, 1, {1, 0, 0}, Eigen::Matrix3d::Identity(), EdgeKind::odometry);
  REQUIRE(graph.set_anchor(1) == GraphStatus::ok);
  const OptimizeSummary two = optimizer.optimize(graph, 20);
  CHECK(two.state == OptimizerState::converged);
  CHECK(two.cost_final < 1e-20);
  CHECK(graph.pose(1).x == 5.0);
  CHECK(graph.pose(0).x == Approx(4.0));
  CHECK(graph.pose(0).y == Approx(5.0));
  PoseGraph empty;
  REQUIRE(empty.reserve({}));
  const Status s = optimizer.prepare(empty);
  REQUIRE_FALSE(s);
  CHECK(s.message().find("no nodes") != std::string::npos);
}

TEST_CASE("linear solvers: 3x3-block LDL' and Eigen's simplicial LDL' agree") {
  test::SyntheticGraph s = test::heading_noise_loop(120, 0.02);
  PoseGraph block = test::copy_of(s.graph), eigen = test::copy_of(s.graph);
  for (auto [graph, solver] :
       {std::pair<PoseGraph*, LinearSolver>{&block, LinearSolver::block_ldlt},
        std::pair<PoseGraph*, LinearSolver>{&eigen, LinearSolver::eigen_ldlt}}) {
    OptimizerOptions o = test::options_for_capacity(*graph);
    o.linear_solver = solver;
    o.algorithm = Algorithm::gauss_newton;
    Optimizer optimizer;
    REQUIRE(optimizer.reserve(o));
    REQUIRE(optimizer.optimize(*graph, 50).state == OptimizerState::converged);
  }
  for (std::size_t i = 0; i < block.node_count(); ++i) {
    CHECK(std::abs(block.pose(i).x - eigen.pose(i).x) < 1e-9);
    CHECK(std::abs(block.pose(i).y - eigen.pose(i).y) < 1e-9);
    CHECK(std::abs(wrap_angle(block.pose(i).yaw - eigen.pose(i).yaw)) < 1e-9);
  }
  // Both solve H x = e_k to the same columns (the marginals' building block).
  Optimizer a, b;
  OptimizerOptions oa = test::options_for_capacity(block), ob = test::options_for_capacity(block);
  oa.linear_solver = LinearSolver::block_ldlt;
  ob.linear_solver = LinearSolver::eigen_ldlt;
  REQUIRE(a.reserve(oa));
  REQUIRE(b.reserve(ob));
  REQUIRE(a.factorize_information(block));
  REQUIRE(b.factorize_information(block));
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(a.variable_count()));
  rhs(100) = 1.0;
  rhs(7) = -2.0;
  Eigen::VectorXd xa, xb;
  REQUIRE(a.solve_information(rhs, &xa));
  REQUIRE(b.solve_information(rhs, &xb));
  CHECK((xa - xb).cwiseAbs().maxCoeff() < 1e-9 * xb.cwiseAbs().maxCoeff());
}

TEST_CASE("rotation-first in place: same start as initialize_rotation_first; phases checked") {
  test::SyntheticGraph s = drifting_lap();
  PoseGraph reference = test::copy_of(s.graph), in_place = test::copy_of(s.graph, 1);
  REQUIRE(initialize_rotation_first(reference));
  Optimizer optimizer;
  REQUIRE(optimizer.reserve(test::options_for_capacity(in_place)));
  // Phase 1 first is refused and leaves the graph as it was.
  const Pose2 before = in_place.pose(50);
  CHECK_FALSE(optimizer.rotation_first_phase(in_place, 1));
  CHECK(optimizer.last_error().find("phase 1 needs phase 0") != std::string::npos);
  CHECK(in_place.pose(50).x == before.x);
  REQUIRE(optimizer.rotation_first_phase(in_place, 0));
  CHECK(in_place.pose(50).x == before.x);  // phase 0 keeps the angles to itself
  REQUIRE(optimizer.rotation_first_phase(in_place, 1));
  for (std::size_t i = 0; i < in_place.node_count(); ++i) {
    CHECK(in_place.pose(i).x == Approx(reference.pose(i).x).margin(1e-9));
    CHECK(in_place.pose(i).y == Approx(reference.pose(i).y).margin(1e-9));
    CHECK(in_place.pose(i).yaw == Approx(reference.pose(i).yaw).margin(1e-12));
  }
  // A graph that grew between the phases is refused.
  REQUIRE(optimizer.rotation_first_phase(in_place, 0));
  const std::int32_t last = static_cast<std::int32_t>(in_place.node_count()) - 1;
  REQUIRE(in_place.add_node(in_place.pose(static_cast<std::size_t>(last)), 0, 0) ==
          GraphStatus::ok);
  REQUIRE(in_place.add_edge(last, last + 1, Pose2{}, Eigen::Matrix3d::Identity(),
                            EdgeKind::odometry) == GraphStatus::ok);
  CHECK_FALSE(optimizer.rotation_first_phase(in_place, 1));
}

TEST_CASE("restarting optimiser: a warm start stuck under DCS is replaced by the rotation-first") {
  // 8 rad of heading drift, every closure far off at the odometry start: DCS (phi 100, the
  // engine's) switches the closures off and LM stays there.
  test::SyntheticGraph s = drifting_lap();
  REQUIRE(initialize_odometry(s.graph));
  OptimizerOptions o = test::options_for_capacity(s.graph);
  o.robust_kernel = RobustKernel::dcs;
  o.dcs_phi = 100.0;
  const auto run = [](auto& optimizer, PoseGraph& graph) {
    StepReport r;
    for (int slice = 0; slice < 2000; ++slice) {
      r = optimizer.step(graph, 1);
      if (r.state != OptimizerState::running) break;
    }
    return r;
  };
  PoseGraph warm = test::copy_of(s.graph), restarted = test::copy_of(s.graph),
            reference = test::copy_of(s.graph);
  Optimizer plain;
  REQUIRE(plain.reserve(o));
  const StepReport warm_end = run(plain, warm);
  RestartingOptimizer restarting;
  REQUIRE(restarting.reserve(o, RestartOptions{}));
  const StepReport restarted_end = run(restarting, restarted);
  REQUIRE(initialize_rotation_first(reference));
  Optimizer from_rotation;
  REQUIRE(from_rotation.reserve(o));
  const StepReport reference_end = run(from_rotation, reference);
  WARN("robust cost: warm " << warm_end.cost << ", restarting " << restarted_end.cost
                            << ", rotation-first " << reference_end.cost);
  CHECK(warm_end.cost > 10.0 * reference_end.cost);
  CHECK(restarted_end.state == OptimizerState::converged);
  CHECK(restarting.restarts_tried() == 1);
  CHECK(restarting.restarts_kept() == 1);
  CHECK(restarted_end.cost == Approx(reference_end.cost).epsilon(1e-9));
  CHECK(chi2(restarted) == Approx(chi2(reference)).epsilon(1e-9));
}

TEST_CASE(
    "restarting optimiser: a restart cut short by a new keyframe puts the warm optimum back") {
  test::SyntheticOptions so;
  so.nodes = 60;
  so.side_steps = 10;
  so.seed = 3;
  test::SyntheticGraph s = test::make_synthetic(so);
  REQUIRE(initialize_odometry(s.graph));
  RestartOptions every;  // every optimum looks suspicious
  every.cost_ratio = 0.0;
  every.cost_margin = 0.0;
  PoseGraph graph = test::copy_of(s.graph, 1);
  RestartingOptimizer optimizer;
  REQUIRE(optimizer.reserve(test::options_for_capacity(graph), every));
  StepReport r;
  do {
    r = optimizer.step(graph, 1);
  } while (!optimizer.restarting());
  CHECK(r.state == OptimizerState::running);
  std::vector<Pose2> warm_optimum;
  for (std::size_t i = 0; i < graph.node_count(); ++i) warm_optimum.push_back(graph.pose(i));
  r = optimizer.step(graph, 1);  // the rotation phase
  REQUIRE(optimizer.rotations_solved());
  const std::int32_t last = static_cast<std::int32_t>(graph.node_count()) - 1;
  const Pose2 z{0.5, 0.0, 0.1};
  REQUIRE(graph.add_node(Pose2{99.0, 99.0, 0.0}, 0, 0) == GraphStatus::ok);
  REQUIRE(graph.add_edge(last, last + 1, z, Eigen::Matrix3d::Identity(), EdgeKind::odometry) ==
          GraphStatus::ok);
  r = optimizer.step(graph, 1);  // the translation phase refuses the grown graph
  CHECK(r.state == OptimizerState::converged);
  CHECK_FALSE(optimizer.restarting());
  CHECK(optimizer.restarts_kept() == 0);
  for (std::size_t i = 0; i < warm_optimum.size(); ++i) {
    CHECK(graph.pose(i).x == warm_optimum[i].x);
    CHECK(graph.pose(i).yaw == warm_optimum[i].yaw);
  }
  // The new keyframe is placed by its odometry from the restored previous one.
  const Pose2 expected = warm_optimum.back().compose(z);
  CHECK(graph.pose(static_cast<std::size_t>(last + 1)).x == expected.x);
  CHECK(graph.pose(static_cast<std::size_t>(last + 1)).y == expected.y);
}
