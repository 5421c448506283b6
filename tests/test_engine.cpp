#include <catch2/catch.hpp>
#include <cmath>

#include "engine/engine.hpp"
#include "engine/memory_budget.hpp"
#include "tests/engine_fixture.hpp"
#include "tests/support.hpp"

using namespace sae;

TEST_CASE("same seed twice gives the same output hash; another seed a different one") {
  const auto run = [](std::uint64_t seed) {
    test::SimulatedRobot robot;
    REQUIRE(robot.build(1, seed, 1.0));
    robot.engine->run(60.0);
    return robot.engine->output_hash();
  };
  const std::uint64_t a = run(7);
  const std::uint64_t b = run(7);
  const std::uint64_t c = run(8);
  CHECK(a == b);
  CHECK(a != c);
}

TEST_CASE("the tick loop runs at the control rate on the HAL clock and snapshots at their rate") {
  test::SimulatedRobot robot;
  REQUIRE(robot.build(1, 1, 1.0));
  robot.engine->run(10.0);
  // 10 s at 10 Hz: ticks at t = 0, 0.1, ..., 10.0 (the last deadline is still inside the limit).
  CHECK(robot.engine->statistics().ticks() == 101);
  CHECK(robot.sim.now_ns() == hal::from_seconds(10.0));
  // 2 Hz snapshots from t = 0: 0, 0.5, ..., 10.0.
  CHECK(robot.engine->counters().snapshots == 21);
  // Depth at 10 Hz.
  CHECK(robot.engine->counters().depth_frames >= 99);
}

TEST_CASE("the gyro is calibrated standing still before the mission moves the robot") {
  test::SimulatedRobot robot;
  REQUIRE(robot.build(1, 3, 1.0));
  robot.engine->start();
  CHECK(robot.engine->state() == engine::EngineState::calibrating);
  for (int i = 0; i < 10; ++i) {
    robot.step();
    CHECK(robot.engine->last_command().linear_m_s == 0.0);
    CHECK(robot.engine->last_command().angular_rad_s == 0.0);
  }
  robot.step(5);
  CHECK(robot.engine->state() == engine::EngineState::running);
  CHECK(robot.sim.distance_travelled_m() == 0.0);
}

TEST_CASE("pause holds the robot still, resume carries on, stop ends the run") {
  test::SimulatedRobot robot;
  REQUIRE(robot.build(1, 2, 1.0));
  robot.engine->start();
  // 15 s: long enough to be under way (the start is slow: the unobserved-space check holds the
  // robot back until it has looked at the cells beside it).
  robot.step(150);
  REQUIRE(robot.sim.distance_travelled_m() > 0.5);
  robot.engine->pause();
  CHECK(robot.engine->state() == engine::EngineState::paused);
  robot.step(20);  // braking: the base decelerates within its limits
  const double held = robot.sim.distance_travelled_m();
  robot.step(50);
  CHECK(robot.sim.distance_travelled_m() == Approx(held).margin(1e-9));
  CHECK(robot.engine->last_command().linear_m_s == 0.0);
  robot.engine->resume();
  robot.step(100);
  CHECK(robot.sim.distance_travelled_m() > held + 0.5);
  robot.engine->stop();
  CHECK(robot.engine->state() == engine::EngineState::stopped);
  const auto ticks = robot.engine->statistics().ticks();
  robot.engine->run(100.0);  // returns at once
  CHECK(robot.engine->statistics().ticks() == ticks);
  robot.step(1);  // a stopped engine still ticks perception and commands standstill
  CHECK(robot.engine->last_command().linear_m_s == 0.0);
  CHECK(robot.engine->last_command().angular_rad_s == 0.0);
}

TEST_CASE("with perfect odometry the believed pose is the true pose in the map frame") {
  test::SimulatedRobot robot;
  REQUIRE(robot.build(1, 4, 0.0));
  robot.engine->run(120.0);
  REQUIRE(robot.sim.distance_travelled_m() > 10.0);
  const Pose2 truth = robot.sim.true_start_pose().between(robot.sim.true_pose());
  const Pose2 belief = robot.engine->pose();
  // Only the integration error of 10 Hz encoder midpoint steps against 200 Hz physics remains.
  CHECK(std::hypot(truth.x - belief.x, truth.y - belief.y) < 0.02);
  CHECK(std::fabs(wrap_angle(truth.yaw - belief.yaw)) < 0.01);
}

TEST_CASE("a configuration over the memory budget is refused with every reservation listed") {
  test::SimulatedRobot robot;
  engine::EngineOptions options;
  options.memory_budget_bytes =
      4u << 20;  // 4 MiB: the default 40 m x 40 m grid alone needs 2.4 MiB twice
  const Status s = robot.build(1, 1, 1.0, options);
  REQUIRE_FALSE(s);
  const std::string& m = s.message();
  CHECK(m.find("memory budget exceeded") != std::string::npos);
  CHECK(m.find("engine.memory_budget_bytes") != std::string::npos);
  for (const char* name : {"occupancy grid", "world snapshot", "keyframes with scans",
                           "motion planner", "tick statistics", "total"})
    CHECK(m.find(name) != std::string::npos);
  CHECK(m.find("4194304") != std::string::npos);
}

TEST_CASE("the default configuration fits the default 64 MiB budget") {
  test::SimulatedRobot robot;
  REQUIRE(robot.build(1, 1, 1.0, engine::EngineOptions{}));
  const engine::MemoryBudget& budget = robot.engine->budget();
  CHECK(budget.budget_bytes() == 64u * 1024u * 1024u);
  CHECK(budget.total_bytes() <= budget.budget_bytes());
  // The store the default world's SAE run needs (2 724 keyframes stored, 386 culled after the
  // first 2 048), with room to spare: no capacity fills on the 20-episode set.
  CHECK(robot.engine->visual().store().capacity() == 3072);
  CHECK(robot.engine->keyframes().capacity() == 6144);
}

TEST_CASE("a stage budget below the stage's most work in one tick is refused, naming both") {
  // The default 40 m x 40 m map at 5 cm is 800 x 800 = 640000 cells, and the keyframe capacity is
  // 6144: the snapshot hashes at most every cell (after a map rebuild) and lists every keyframe,
  // 646144 work units. The motion planner's default local field is 80 x 80 cells (4 m square at
  // 5 cm; cleared, swept twice and filled: 4 x 6400) and its dynamic window 7 speeds x 15 turn
  // rates x 15 rollout steps (1.5 s at 0.1 s): 25600 + 1575 = 27175 work units.
  struct Case {
    std::size_t engine::TickBudgetOptions::*field;
    std::size_t bound;
    const char* key;
  };
  for (const Case& c : {Case{&engine::TickBudgetOptions::snapshot_work_units, 646144,
                             "tick_budget.snapshot_work_units"},
                        Case{&engine::TickBudgetOptions::motion_work_units, 27175,
                             "tick_budget.motion_work_units"}}) {
    INFO(c.key);
    engine::EngineOptions options;
    options.tick_budget.*c.field = c.bound - 1;
    test::SimulatedRobot refused;
    const Status s = refused.build(1, 1, 1.0, options);
    REQUIRE_FALSE(s);
    CHECK(s.message().find(std::string(c.key) + " = " + std::to_string(c.bound - 1)) !=
          std::string::npos);
    CHECK(s.message().find(std::to_string(c.bound)) != std::string::npos);
    options.tick_budget.*c.field = c.bound;
    test::SimulatedRobot accepted;
    CHECK(accepted.build(1, 1, 1.0, options));
  }
}

TEST_CASE("memory budget arithmetic") {
  engine::MemoryBudget budget(1000);
  budget.add("a", 400);
  budget.add("b", 600);
  CHECK(budget.total_bytes() == 1000);
  CHECK(budget.check());
  budget.add("c", 1);
  const Status s = budget.check();
  REQUIRE_FALSE(s);
  CHECK(s.message().find("reserves 1001 bytes") != std::string::npos);
}

TEST_CASE("invalid engine options name the field") {
  engine::EngineOptions options;
  options.control_rate_hz = -5.0;
  options.snapshot_rate_hz = 50.0;
  const Status s = options.validate();
  REQUIRE_FALSE(s);
  CHECK(s.message().find("engine.control_rate_hz = -5 Hz") != std::string::npos);
  options = engine::EngineOptions{};
  options.map.resolution_m = 0.0;
  const Status g = options.validate();
  REQUIRE_FALSE(g);
  CHECK(g.message().find("resolution_m = 0 m") != std::string::npos);
}

TEST_CASE("the keyframe store refuses keyframes at capacity and the engine counts them") {
  test::SimulatedRobot robot;
  engine::EngineOptions options;
  options.keyframes.capacity = 5;
  REQUIRE(robot.build(1, 1, 1.0, options));
  robot.engine->run(60.0);
  CHECK(robot.engine->keyframes().size() == 5);
  CHECK(robot.engine->counters().keyframes_refused_capacity > 0);
  // Mapping goes on at capacity.
  CHECK(robot.engine->counters().depth_frames > 500);
}

TEST_CASE("a requested keyframe is taken on the next depth frame, standing still") {
  test::SimulatedRobot robot;
  REQUIRE(robot.build(1, 2, 0.0));
  robot.engine->start();
  robot.engine->pause();  // stands still: the keyframe policy never fires after the first
  robot.step(30);
  const std::size_t before = robot.engine->keyframes().size();
  robot.step(10);
  CHECK(robot.engine->keyframes().size() == before);
  robot.engine->request_keyframe();
  robot.step(2);
  CHECK(robot.engine->keyframes().size() == before + 1);
  robot.step(10);
  CHECK(robot.engine->keyframes().size() == before + 1);  // one request, one keyframe
}

TEST_CASE(
    "scheduled zero-velocity holds: the base brakes within its limits, stands still until "
    "the gyro bias is re-estimated, then the route carries on") {
  engine::EngineOptions options;
  options.zero_velocity_period_s = 20.0;
  test::SimulatedRobot robot;
  REQUIRE(robot.build(1, 2, 1.0, options));
  robot.engine->start();
  const hal::BaseLimits limits = robot.sim.hal().drive.limits();
  const double dt_s = 0.1;
  std::uint64_t holds_seen = 0;
  int hold_ticks = 0, longest_hold_ticks = 0;
  double previous_linear = 0.0, previous_angular = 0.0;
  for (int tick = 0; tick < 1200; ++tick) {  // 120 s
    const std::size_t updates_before = robot.engine->dead_reckoning().bias_updates();
    robot.engine->tick();
    robot.sim.advance_to(robot.sim.now_ns() + hal::from_seconds(dt_s));
    const hal::VelocityCommand c = robot.engine->last_command();
    const std::uint64_t holds = robot.engine->counters().zero_velocity_holds;
    // A hold ends in the tick its bias update is made; that tick's command drives on.
    const bool updated = robot.engine->dead_reckoning().bias_updates() > updates_before;
    if ((holds != holds_seen || hold_ticks > 0) && !updated) {
      // Inside a hold: braking never asks for more than the acceleration limits allow.
      CHECK(std::fabs(c.linear_m_s) <= std::fabs(previous_linear) + 1e-12);
      CHECK(std::fabs(c.angular_rad_s) <= std::fabs(previous_angular) + 1e-12);
      CHECK(std::fabs(c.linear_m_s - previous_linear) <=
            limits.max_linear_accel_m_s2 * dt_s + 1e-9);
      CHECK(std::fabs(c.angular_rad_s - previous_angular) <=
            limits.max_angular_accel_rad_s2 * dt_s + 1e-9);
      ++hold_ticks;
    } else if (hold_ticks > 0) {
      longest_hold_ticks = std::max(longest_hold_ticks, hold_ticks);
      hold_ticks = 0;
    }
    holds_seen = holds;
    previous_linear = c.linear_m_s;
    previous_angular = c.angular_rad_s;
  }
  const engine::EngineCounters& counters = robot.engine->counters();
  INFO(counters.zero_velocity_holds << " holds, " << robot.engine->dead_reckoning().bias_updates()
                                    << " bias updates");
  // 120 s less the 1 s calibration, a hold about every 20 s of running without an update.
  CHECK(counters.zero_velocity_holds >= 4);
  CHECK(counters.zero_velocity_holds <= 6);
  CHECK(counters.zero_velocity_holds_timed_out == 0);
  CHECK(robot.engine->dead_reckoning().bias_updates() >= counters.zero_velocity_holds);
  // Braking from 0.3 m/s at 0.5 m/s^2 (0.6 s), then 0.3 s settle + 0.5 s at rest: about 1.5 s.
  CHECK(longest_hold_ticks >= 12);
  CHECK(longest_hold_ticks <= 25);
  CHECK(robot.sim.distance_travelled_m() > 10.0);  // the route went on after each hold
  CHECK(robot.route.state() == fsm::MissionState::running);

  // Off: no hold in the same run.
  engine::EngineOptions off;
  off.zero_velocity_period_s = 0.0;
  test::SimulatedRobot other;
  REQUIRE(other.build(1, 2, 1.0, off));
  other.engine->start();
  for (int tick = 0; tick < 600; ++tick) {
    other.engine->tick();
    other.sim.advance_to(other.sim.now_ns() + hal::from_seconds(dt_s));
  }
  CHECK(other.engine->counters().zero_velocity_holds == 0);
}
