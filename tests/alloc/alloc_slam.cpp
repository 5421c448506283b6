// Proves that the SLAM back-end allocates nothing after start-up, also when loop closures and new
// keyframes change the block sparsity pattern (new ordering, elimination tree and factor layout):
// the global operator new is replaced by a counter in this executable.
#include <catch2/catch.hpp>
#include <cmath>

#include "algos/slam/optimizer.hpp"
#include "algos/slam/pose_graph.hpp"
#include "algos/slam/restarting_optimizer.hpp"
#include "engine/allocation_counter.hpp"
#include "hal/support/random.hpp"
#include "tests/engine_fixture.hpp"

using namespace sae;

TEST_CASE("loop closures, optimisation and map rebuild inside the tick loop allocate nothing") {
  test::SimulatedRobot robot;
  REQUIRE(robot.build(1, 6, 1.0));
  robot.engine->start();
  robot.step(600);
  REQUIRE(robot.engine->keyframes().size() > 60);
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity() * 400.0;
  // Warm-up closure: the optimiser sizes its workspace for the graph's pattern.
  robot.engine->add_loop_closure(0, robot.engine->keyframes().size() - 1, Pose2{}, information);
  robot.step(300);
  REQUIRE(robot.engine->slam().rebuilds() == 1);
  engine::AllocationScope scope;
  for (int k = 0; k < 3; ++k) {
    const std::size_t n = robot.engine->keyframes().size();
    robot.engine->add_loop_closure(n / 2, n - 1, Pose2{}, information);
    robot.step(200);
  }
  CHECK(robot.engine->slam().rebuilds() == 4);
  CHECK(scope.allocations() == 0);
}

namespace {

using namespace sae::algos::slam;

// A robot driving laps of a 10 x 10 m square in 1 m steps; odometry = truth + noise.
struct Lap {
  Random random{17};
  std::vector<Pose2> truth;
  Eigen::Matrix3d information = Eigen::Vector3d(400.0, 400.0, 2500.0).asDiagonal();

  Pose2 truth_at(std::size_t k) const {
    Pose2 pose;
    for (std::size_t i = 0; i < k; ++i)
      pose = pose.compose({1.0, 0.0, (i + 1) % 10 == 0 ? kPi / 2 : 0.0});
    return pose;
  }
  // Appends keyframe k at its odometry guess with its odometry edge.
  void add_keyframe(PoseGraph& graph) {
    const std::size_t k = graph.node_count();
    truth.push_back(truth_at(k));
    if (k == 0) {
      REQUIRE(graph.add_node(truth[0], 0, 0) == GraphStatus::ok);
      return;
    }
    const Pose2 exact = truth[k - 1].between(truth[k]);
    const Pose2 z{exact.x + 0.05 * random.normal(), exact.y + 0.05 * random.normal(),
                  exact.yaw + 0.02 * random.normal()};
    REQUIRE(graph.add_node(graph.pose(k - 1).compose(z), static_cast<std::int64_t>(k), 0) ==
            GraphStatus::ok);
    REQUIRE(graph.add_edge(static_cast<std::int32_t>(k - 1), static_cast<std::int32_t>(k), z,
                           information, EdgeKind::odometry) == GraphStatus::ok);
  }
  void close_loop(PoseGraph& graph, std::size_t i, std::size_t j) {
    REQUIRE(graph.add_edge(static_cast<std::int32_t>(i), static_cast<std::int32_t>(j),
                           truth[i].between(truth[j]), information,
                           EdgeKind::loop_closure) == GraphStatus::ok);
  }
};

// Steps `optimizer` a slice at a time until it stops running, for at most `max_slices` slices.
template <typename AnyOptimizer>
StepReport run_to_convergence(AnyOptimizer& optimizer, PoseGraph& graph, int max_slices) {
  StepReport r;
  for (int slice = 0; slice < max_slices; ++slice) {
    r = optimizer.step(graph, 1);
    if (r.state != OptimizerState::running) break;
  }
  return r;
}

// The engine's kernel (DCS, phi 100) on an optimiser sized for the graph.
OptimizerOptions dcs_options(const PoseGraphOptions& graph_options) {
  OptimizerOptions o;
  o.max_nodes = graph_options.max_nodes;
  o.max_edges = graph_options.max_edges;
  o.robust_kernel = RobustKernel::dcs;
  o.dcs_phi = 100.0;
  return o;
}

// The graph both optimiser cases grow (400 nodes, 1600 edges), the laps that grow it and the
// options of an optimiser for it with the engine's kernel.
struct LapGraph {
  PoseGraphOptions options;
  PoseGraph graph;
  Lap lap;
  OptimizerOptions dcs;
  LapGraph() {
    options.max_nodes = 400;
    options.max_edges = 1600;
    REQUIRE(graph.reserve(options));
    lap.truth.reserve(options.max_nodes);
    dcs = dcs_options(options);
  }
  // Two and a half laps of odometry (100 keyframes) and a warm-up closure.
  void start() {
    for (int k = 0; k < 100; ++k) lap.add_keyframe(graph);
    lap.close_loop(graph, 0, 40);
  }
  // Ten keyframes more, closed to the same place one lap earlier and to one two laps earlier.
  void add_round() {
    for (int k = 0; k < 10; ++k) lap.add_keyframe(graph);
    const std::size_t last = graph.node_count() - 1;
    lap.close_loop(graph, last - 40, last);
    lap.close_loop(graph, last - 80, last - 5);
  }
};

}  // namespace

TEST_CASE("optimiser: new loop closures and keyframes change the pattern without allocating") {
  REQUIRE(engine::allocation_counting_enabled());
  LapGraph grown;
  PoseGraph& graph = grown.graph;
  Optimizer optimizer;
  REQUIRE(optimizer.reserve(grown.dcs));
  // A tight optimiser on the same graph: its capacity outcome must not allocate either.
  OptimizerOptions tight_options = grown.dcs;
  tight_options.max_factor_blocks = 150;
  Optimizer tight;
  REQUIRE(tight.reserve(tight_options));

  grown.start();
  REQUIRE(run_to_convergence(optimizer, graph, 100).state == OptimizerState::converged);
  const int analyses = optimizer.analyze_count();
  const double error_before = distance(graph.pose(99).position(), grown.lap.truth[99].position());

  engine::AllocationScope scope;
  for (int round = 0; round < 6; ++round) {
    grown.add_round();
    CHECK(run_to_convergence(optimizer, graph, 100).state == OptimizerState::converged);
  }
  const StepReport refused = tight.step(graph, 1);
  const std::uint64_t allocations = scope.allocations();
  CHECK(allocations == 0);
  CHECK(scope.bytes() == 0);
  // The pattern really changed every round, and the closures did their work.
  CHECK(optimizer.analyze_count() >= analyses + 6);
  CHECK(refused.state == OptimizerState::capacity_reached);
  CHECK(tight.last_error().find("max_factor_blocks is 150") != std::string::npos);
  const double error_after = distance(graph.pose(99).position(), grown.lap.truth[99].position());
  WARN("keyframe 99 position error " << error_before << " m -> " << error_after << " m, factor "
                                     << optimizer.factor_blocks() << " blocks");
  CHECK(graph.node_count() == 160);
  double sum = 0.0;
  for (std::size_t i = 0; i < graph.node_count(); ++i) {
    const double d = distance(graph.pose(i).position(), grown.lap.truth[i].position());
    sum += d * d;
  }
  CHECK(std::sqrt(sum / static_cast<double>(graph.node_count())) < 0.3);
}

TEST_CASE("restarting optimiser: rotation-first restarts, kept or undone, allocate nothing") {
  REQUIRE(engine::allocation_counting_enabled());
  LapGraph grown;
  PoseGraph& graph = grown.graph;
  RestartOptions restart;
  restart.cost_ratio = 0.0;  // every optimum looks suspicious: a restart after every closure
  restart.cost_margin = 0.0;
  RestartingOptimizer optimizer;
  REQUIRE(optimizer.reserve(grown.dcs, restart));
  const auto run = [&] { return run_to_convergence(optimizer, graph, 200); };
  grown.start();
  REQUIRE(run().state == OptimizerState::converged);

  engine::AllocationScope scope;
  for (int round = 0; round < 6; ++round) {
    grown.add_round();
    CHECK(run().state == OptimizerState::converged);
  }
  // A keyframe arriving between the two phases of a restart: the restart is undone (the
  // futile-restart guard may hold the next try back, so this round may not restart at all).
  for (int k = 0; k < 5; ++k) grown.lap.add_keyframe(graph);
  grown.lap.close_loop(graph, graph.node_count() - 41, graph.node_count() - 1);
  StepReport r;
  do {
    r = optimizer.step(graph, 1);
  } while (r.state == OptimizerState::running && !optimizer.rotations_solved());
  if (optimizer.rotations_solved()) grown.lap.add_keyframe(graph);
  CHECK(run().state == OptimizerState::converged);
  CHECK(scope.allocations() == 0);
  CHECK(scope.bytes() == 0);
  CHECK(optimizer.restarts_tried() >= 2);
  WARN("restarts tried " << optimizer.restarts_tried() << ", kept " << optimizer.restarts_kept());
}
