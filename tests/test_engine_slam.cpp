// The SLAM back-end inside the engine: loop closures computed from simulator ground truth (with
// noise) are injected here, in the test only, to check that they correct the trajectory and the
// map. sae-sim never does this: its closures come from the visual front-end.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "hal/support/random.hpp"
#include "tests/engine_fixture.hpp"

using namespace sae;

namespace {

struct Outcome {
  double ate_rmse_m = 0.0;
  double final_error_m = 0.0;
  std::uint64_t closures = 0;
  std::uint64_t rebuilds = 0;
};

// Drives the scripted tour for `duration_s`; with `close_loops`, whenever the newest keyframe is
// truly within 0.8 m of a keyframe at least 40 keyframes older, adds the true relative pose
// (plus noise) as a loop closure.
Outcome drive(bool close_loops, double duration_s) {
  test::SimulatedRobot robot;
  engine::EngineOptions options;
  // Only the closures this test adds: the visual front-end's own would blur the comparison.
  options.visual.loop_closure_enabled = false;
  // The route as it was driven when this test was written: with the motion planner's
  // unobserved-space check the path changes, and on that path this seed's drift happens to stay
  // small (open-loop ATE 0.18 m instead of 0.46 m), which leaves closures little to correct.
  options.motion.unobserved_margin_m = -1.0;
  REQUIRE(robot.build(1, 21, 2.0, options));
  robot.engine->start();
  std::vector<Pose2> true_keyframes;
  Random noise(99);
  double sum_sq = 0.0;
  std::size_t samples = 0;
  std::size_t last_checked = 0;
  for (int tick = 0; tick < static_cast<int>(duration_s * 10); ++tick) {
    robot.engine->tick();
    const auto& keyframes = robot.engine->keyframes();
    while (true_keyframes.size() < keyframes.size())
      true_keyframes.push_back(robot.sim.true_pose());
    if (close_loops && keyframes.size() > last_checked + 5) {
      last_checked = keyframes.size();
      const std::size_t j = keyframes.size() - 1;
      for (std::size_t i = 0; i + 40 < j; i += 3) {
        if (distance(true_keyframes[i].position(), true_keyframes[j].position()) > 0.8) continue;
        Pose2 z = true_keyframes[i].between(true_keyframes[j]);
        z.x += noise.normal(0.0, 0.02);
        z.y += noise.normal(0.0, 0.02);
        z.yaw += noise.normal(0.0, 0.01);
        Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
        information(0, 0) = information(1, 1) = 1.0 / (0.03 * 0.03);
        information(2, 2) = 1.0 / (0.015 * 0.015);
        robot.engine->add_loop_closure(i, j, z, information);
        break;
      }
    }
    robot.sim.advance_to(robot.sim.now_ns() + hal::from_seconds(0.1));
    const Pose2 truth = robot.sim.true_start_pose().between(robot.sim.true_pose());
    const Pose2 belief = robot.engine->pose();
    sum_sq +=
        (truth.x - belief.x) * (truth.x - belief.x) + (truth.y - belief.y) * (truth.y - belief.y);
    ++samples;
  }
  Outcome out;
  out.ate_rmse_m = std::sqrt(sum_sq / static_cast<double>(samples));
  const Pose2 truth = robot.sim.true_start_pose().between(robot.sim.true_pose());
  out.final_error_m =
      std::hypot(truth.x - robot.engine->pose().x, truth.y - robot.engine->pose().y);
  out.closures = robot.engine->slam().loop_closures();
  out.rebuilds = robot.engine->slam().rebuilds();
  return out;
}

}  // namespace

TEST_CASE("loop closures from ground truth lower the trajectory error and rebuild the map") {
  const Outcome open_loop = drive(false, 400.0);
  const Outcome closed = drive(true, 400.0);
  INFO("open loop ATE " << open_loop.ate_rmse_m << " m, with closures " << closed.ate_rmse_m
                        << " m (" << closed.closures << " closures, " << closed.rebuilds
                        << " rebuilds)");
  CHECK(open_loop.closures == 0);
  CHECK(closed.closures >= 5);
  CHECK(closed.rebuilds >= 1);
  CHECK(closed.ate_rmse_m < 0.7 * open_loop.ate_rmse_m);
  CHECK(closed.final_error_m < open_loop.final_error_m);
}

TEST_CASE("scan-matched edges join nearby keyframes with their true relative pose") {
  // The engine's own depth scans, ICP by the odometry calibrator, edges in the graph: each
  // checked against the simulator's true poses of its two keyframes.
  for (const bool enabled : {false, true}) {
    test::SimulatedRobot robot;
    engine::EngineOptions options;
    options.slam.scan_match_edges = enabled;
    REQUIRE(robot.build(1, 21, 1.0, options));
    robot.engine->start();
    std::vector<Pose2> true_keyframes;
    for (int tick = 0; tick < 1200; ++tick) {
      robot.engine->tick();
      while (true_keyframes.size() < robot.engine->keyframes().size())
        true_keyframes.push_back(robot.sim.true_pose());
      robot.sim.advance_to(robot.sim.now_ns() + hal::from_seconds(0.1));
    }
    const algos::slam::SlamBackend& slam = robot.engine->slam();
    const algos::slam::PoseGraph& graph = slam.graph();
    std::size_t scan_edges = 0, consistent = 0;
    double worst_chi2 = 0.0, chi2_sum = 0.0;
    for (std::size_t k = 0; k < graph.edge_count(); ++k) {
      const algos::slam::PoseEdge& e = graph.edge(k);
      if (e.kind != algos::slam::EdgeKind::scan_match) continue;
      ++scan_edges;
      REQUIRE(e.from < e.to);
      REQUIRE(static_cast<std::size_t>(e.to) < true_keyframes.size());
      const Pose2 truth = true_keyframes[static_cast<std::size_t>(e.from)].between(
          true_keyframes[static_cast<std::size_t>(e.to)]);
      const Eigen::Vector3d error(e.measurement.x - truth.x, e.measurement.y - truth.y,
                                  wrap_angle(e.measurement.yaw - truth.yaw));
      const double chi2 = error.dot(e.information * error);
      worst_chi2 = std::max(worst_chi2, chi2);
      chi2_sum += chi2;
      // Beyond 16.3 a 3-dof chi2 falls with probability 0.001.
      if (chi2 < 16.3) ++consistent;
    }
    INFO("scan edges " << scan_edges << ", mean chi2 " << chi2_sum / std::max<double>(1, scan_edges)
                       << ", worst " << worst_chi2);
    CHECK(scan_edges == slam.scan_constraints());
    if (!enabled) {
      CHECK(scan_edges == 0);
      continue;
    }
    CHECK(scan_edges >= 20);
    CHECK(robot.engine->odometry_calibrator().constraints() >= scan_edges);
    // Each edge's error against the truth, weighed by its own information: consistent (a
    // chi2 averaging near its 3 degrees of freedom, the inflation of 2 allowing for correlated
    // noise), and no gross error, which would show as a chi2 in the hundreds.
    CHECK(chi2_sum / static_cast<double>(scan_edges) < 9.0);
    CHECK(consistent >= scan_edges * 95 / 100);
    CHECK(worst_chi2 < 100.0);
  }
}

TEST_CASE("a loop closure to an unknown keyframe is refused") {
  test::SimulatedRobot robot;
  REQUIRE(robot.build(1, 1, 1.0));
  robot.engine->run(20.0);
  const std::size_t n = robot.engine->keyframes().size();
  REQUIRE(n >= 2);
  const Eigen::Matrix3d information = Eigen::Matrix3d::Identity();
  CHECK(robot.engine->add_loop_closure(0, n + 10, Pose2{}, information) ==
        algos::slam::LoopClosureResult::unknown_keyframe);
  CHECK(robot.engine->add_loop_closure(1, 1, Pose2{}, information) ==
        algos::slam::LoopClosureResult::unknown_keyframe);
  Eigen::Matrix3d not_positive = Eigen::Matrix3d::Identity();
  not_positive(2, 2) = -1.0;
  CHECK(robot.engine->add_loop_closure(0, 1, Pose2{}, not_positive) ==
        algos::slam::LoopClosureResult::rejected);
  CHECK(robot.engine->slam().loop_closures() == 0);
}

TEST_CASE("a factorisation beyond slam.max_factor_blocks is refused, counted, the map unchanged") {
  // A loop closure from keyframe 1 to keyframe n - 1 makes a cycle of m = n - 1 free nodes (node
  // 0 is the fixed anchor, outside the system): its factor holds the m edges plus at least m - 3
  // fill blocks (a minimal triangulation of a cycle), 2m - 3 >= 75 for n >= 40, which 64 blocks
  // cannot hold; 4096 can.
  for (const std::size_t capacity : {std::size_t{64}, std::size_t{4096}}) {
    test::SimulatedRobot robot;
    engine::EngineOptions options;
    options.visual.loop_closure_enabled = false;
    options.slam.max_edges = 64;
    options.slam.max_factor_blocks = capacity;
    REQUIRE(robot.build(1, 1, 1.0, options));
    robot.engine->start();
    for (int tick = 0; tick < 6000 && robot.engine->keyframes().size() < 40; ++tick) {
      robot.engine->tick();
      robot.sim.advance_to(robot.sim.now_ns() + hal::from_seconds(0.1));
    }
    const std::size_t n = robot.engine->keyframes().size();
    REQUIRE(n >= 40);
    REQUIRE(n <= 64);
    const Pose2 first = robot.engine->keyframes()[1].pose;
    const Pose2 last_before = robot.engine->keyframes()[n - 1].pose;
    // A closure 0.3 m off the chain's estimate, so a successful optimisation moves the poses.
    Pose2 z = first.between(last_before);
    z.x += 0.3;
    Eigen::Matrix3d information = Eigen::Matrix3d::Identity() * 400.0;
    REQUIRE(robot.engine->add_loop_closure(1, n - 1, z, information) ==
            algos::slam::LoopClosureResult::added);
    for (int tick = 0; tick < 200; ++tick) {
      robot.engine->tick();
      robot.sim.advance_to(robot.sim.now_ns() + hal::from_seconds(0.1));
      if (robot.engine->slam().optimisations() > 0 && !robot.engine->slam().busy()) break;
    }
    INFO("capacity " << capacity << ", factor blocks " << robot.engine->slam().factor_blocks());
    CHECK(robot.engine->slam().optimisations() == 1);
    CHECK(robot.engine->slam().factor_block_capacity() == capacity);
    const Pose2 last_after = robot.engine->keyframes()[n - 1].pose;
    const double moved_m = std::hypot(last_after.x - last_before.x, last_after.y - last_before.y);
    if (capacity == 64) {
      CHECK(robot.engine->slam().failed_optimisations() == 1);
      CHECK(robot.engine->slam().rebuilds() == 0);
      CHECK(moved_m < 0.05);  // only the live pose's own motion, never the correction
    } else {
      CHECK(robot.engine->slam().failed_optimisations() == 0);
      CHECK(robot.engine->slam().factor_blocks() >= 2 * (n - 1) - 3);
      CHECK(moved_m > 0.1);
    }
  }
  algos::slam::SlamOptions bad;
  bad.max_factor_blocks = bad.max_edges - 1;
  const Status s = bad.validate();
  REQUIRE_FALSE(s);
  CHECK(s.message().find("slam.max_factor_blocks") != std::string::npos);
}

namespace {
// Turns in place (keyframes every 15 degrees) until told to end.
class SpinMission final : public fsm::Mission {
 public:
  SpinMission() { plan_.reserve(4); }
  const char* name() const override { return "spin"; }
  std::size_t bytes_required() const override { return 0; }
  void tick(const fsm::MissionInput&, fsm::MotionPort& motion) override {
    if (!sent_) {
      plan_.kind = algos::PlanKind::rotate_full_turn;
      plan_.rotation_rad = 20.0 * kPi;
      motion.send(plan_);
      sent_ = true;
    }
  }
  fsm::MissionState state() const override {
    return done ? fsm::MissionState::succeeded : fsm::MissionState::running;
  }
  const char* termination() const override { return done ? "told to end" : ""; }
  bool done = false;

 private:
  algos::Plan plan_;
  bool sent_ = false;
};

struct FinishRun {
  std::uint64_t rebuilds_when_ended = 0, rebuilds_at_finish = 0;
  int finishing_ticks = 0;
  bool still_while_finishing = true;
  bool busy_at_finish = true;
};

// Spins until 30 keyframes exist, adds a loop closure (the true relative pose), ends the mission
// on the same tick and ticks until the engine reports finished.
FinishRun end_with_a_correction_pending(double finish_timeout_s) {
  sim::World world;
  REQUIRE(sim::generate_home(1, sim::HomeGeneratorOptions{}, world));
  sim::SimBackend backend;
  REQUIRE(backend.init(world, sim::SimOptions{}, 5));
  SpinMission mission;
  engine::EngineOptions options;
  options.visual.loop_closure_enabled = false;
  options.finish_timeout_s = finish_timeout_s;
  engine::Engine engine(backend.hal(), mission);
  REQUIRE(engine.configure(options));
  engine.start();
  std::vector<Pose2> truth;
  FinishRun run;
  for (int tick = 0; tick < 6000 && engine.state() != engine::EngineState::finished; ++tick) {
    engine.tick();
    while (truth.size() < engine.keyframes().size()) truth.push_back(backend.true_pose());
    if (!mission.done && engine.keyframes().size() >= 30) {
      Eigen::Matrix3d information = Eigen::Matrix3d::Identity() * 1e4;
      REQUIRE(engine.add_loop_closure(0, 29, truth[0].between(truth[29]), information) ==
              algos::slam::LoopClosureResult::added);
      mission.done = true;
      run.rebuilds_when_ended = engine.slam().rebuilds();
    } else if (engine.state() == engine::EngineState::finishing) {
      ++run.finishing_ticks;
      const hal::VelocityCommand c = engine.last_command();
      if (c.linear_m_s != 0.0 || c.angular_rad_s != 0.0) run.still_while_finishing = false;
    }
    backend.advance_to(backend.now_ns() + hal::from_seconds(0.1));
  }
  REQUIRE(engine.state() == engine::EngineState::finished);
  run.rebuilds_at_finish = engine.slam().rebuilds();
  run.busy_at_finish = engine.slam().busy();
  return run;
}
}  // namespace

TEST_CASE("when the mission ends the engine holds still until the pending correction is mapped") {
  const FinishRun waited = end_with_a_correction_pending(120.0);
  CHECK(waited.finishing_ticks >= 1);
  CHECK(waited.still_while_finishing);
  CHECK_FALSE(waited.busy_at_finish);
  CHECK(waited.rebuilds_at_finish == waited.rebuilds_when_ended + 1);
  // With no time allowed the engine finishes at once and the rebuild never lands.
  const FinishRun hurried = end_with_a_correction_pending(0.0);
  CHECK(hurried.finishing_ticks == 0);
  CHECK(hurried.busy_at_finish);
  CHECK(hurried.rebuilds_at_finish == hurried.rebuilds_when_ended);
}
