// In-place rotation primitives and rotation-aware progress monitoring of the motion planner.
#include <catch2/catch.hpp>

#include "test_motion_support.hpp"

using namespace sae;
using namespace sae::algos;
using sae::test::MotionSim;

namespace {
Plan full_turn(double rotation_rad, double rate_rad_s = 0.0) {
  Plan plan;
  plan.kind = PlanKind::rotate_full_turn;
  plan.rotation_rad = rotation_rad;
  plan.rotation_rate_rad_s = rate_rad_s;
  plan.plan_id = 3;
  return plan;
}
}  // namespace

TEST_CASE("rotate_full_turn accumulates 2*pi of measured rotation and ends reached") {
  MotionSim sim;
  REQUIRE(sim.set_up(4.0, 4.0, {2.0, 2.0, 0.3}));
  sim.planner.set_plan(full_turn(2.0 * kPi));
  CHECK(sim.planner.status().timeout_s == Approx(20.0 + 2.0 * (2.0 * kPi / 0.5)));
  double max_rate = 0.0;
  while (sim.planner.status().outcome == MotionOutcome::active && sim.ticks < 1000) {
    const hal::VelocityCommand c = sim.step();
    max_rate = std::max(max_rate, std::fabs(c.angular_rad_s));
    CHECK(c.angular_rad_s >= 0.0);  // counter-clockwise all the way
  }
  const MotionStatus& st = sim.planner.status();
  CHECK(st.outcome == MotionOutcome::reached);
  CHECK(st.accumulated_rotation_rad == Approx(2.0 * kPi).margin(0.05));
  // Independent check: the simulator's own integral of the executed turn rate.
  CHECK(sim.integrated_yaw_rad == Approx(2.0 * kPi).margin(0.05));
  CHECK(max_rate == Approx(0.5));  // the configured default rate, reached and never exceeded
  // 2*pi at 0.5 rad/s is 12.6 s plus ramps.
  CHECK(sim.ticks >= 126);
  CHECK(sim.ticks <= 150);
  CHECK(distance(sim.pose.position(), {2.0, 2.0}) < 1e-9);  // in place
  CHECK(sim.accel_violations == 0);
  CHECK(sim.limit_violations == 0);
}

TEST_CASE("rotate_full_turn: two clockwise turns at a plan-given rate") {
  MotionSim sim;
  REQUIRE(sim.set_up(4.0, 4.0, {2.0, 2.0, 0.0}));
  sim.planner.set_plan(full_turn(-4.0 * kPi, 0.6));
  double max_rate = 0.0;
  while (sim.planner.status().outcome == MotionOutcome::active && sim.ticks < 1000) {
    const hal::VelocityCommand c = sim.step();
    max_rate = std::max(max_rate, std::fabs(c.angular_rad_s));
    CHECK(c.angular_rad_s <= 0.0);
  }
  CHECK(sim.planner.status().outcome == MotionOutcome::reached);
  CHECK(sim.integrated_yaw_rad == Approx(-4.0 * kPi).margin(0.05));
  CHECK(max_rate == Approx(0.6));
}

TEST_CASE("a 60-second slow spin is progress, not no-progress") {
  MotionSim sim;
  REQUIRE(sim.set_up(4.0, 4.0, {2.0, 2.0, 0.0}));
  // 2*pi at 0.1 rad/s: 62.8 s without any translation, four 15 s progress windows.
  sim.planner.set_plan(full_turn(2.0 * kPi, 0.1));
  sim.run(2000);
  const MotionStatus& st = sim.planner.status();
  CHECK(st.outcome == MotionOutcome::reached);
  CHECK(st.failure == MotionFailure::none);
  CHECK(st.elapsed_s > 60.0);
  CHECK(sim.integrated_yaw_rad == Approx(2.0 * kPi).margin(0.05));
}

TEST_CASE("a spin whose base does not turn fails as no-progress after the window") {
  MotionSim sim;
  REQUIRE(sim.set_up(4.0, 4.0, {2.0, 2.0, 0.0}));
  sim.stuck = true;
  sim.planner.set_plan(full_turn(2.0 * kPi, 0.1));
  sim.run(2000);
  CHECK(sim.planner.status().outcome == MotionOutcome::failed_no_progress);
  CHECK(sim.planner.status().elapsed_s == Approx(15.1));
}

TEST_CASE("an estimator yaw jump (loop closure) is not counted as rotation") {
  MotionSim sim;
  REQUIRE(sim.set_up(4.0, 4.0, {2.0, 2.0, 0.0}));
  sim.planner.set_plan(full_turn(2.0 * kPi));
  for (int i = 0; i < 40; ++i) sim.step();
  sim.pose.yaw = wrap_angle(sim.pose.yaw + 1.0);  // the map frame pose corrects by 1 rad
  sim.run(1000);
  CHECK(sim.planner.status().outcome == MotionOutcome::reached);
  // The base really turned a full turn; the correction did not shorten it.
  CHECK(sim.integrated_yaw_rad == Approx(2.0 * kPi).margin(0.06));
}

TEST_CASE("rotate_to_yaw picks the shorter direction") {
  struct Case {
    double start_rad, target_rad, expected_turn_rad;
  };
  // By hand: -170 deg -> +170 deg is 20 deg clockwise through pi, not 340 deg counter-clockwise.
  const Case cases[] = {{-170.0 * kPi / 180.0, 170.0 * kPi / 180.0, -20.0 * kPi / 180.0},
                        {0.0, 100.0 * kPi / 180.0, 100.0 * kPi / 180.0},
                        {0.0, -100.0 * kPi / 180.0, -100.0 * kPi / 180.0},
                        {3.0, -3.0, 2.0 * kPi - 6.0}};
  for (const Case& c : cases) {
    MotionSim sim;
    REQUIRE(sim.set_up(4.0, 4.0, {2.0, 2.0, c.start_rad}));
    Plan plan;
    plan.kind = PlanKind::rotate_to_yaw;
    plan.final_yaw_rad = c.target_rad;
    sim.planner.set_plan(plan);
    bool wrong_direction = false;
    while (sim.planner.status().outcome == MotionOutcome::active && sim.ticks < 500) {
      const hal::VelocityCommand cmd = sim.step();
      if (cmd.angular_rad_s * c.expected_turn_rad < 0.0) wrong_direction = true;
    }
    INFO("start " << c.start_rad << " target " << c.target_rad);
    CHECK(sim.planner.status().outcome == MotionOutcome::reached);
    CHECK_FALSE(wrong_direction);
    CHECK(sim.integrated_yaw_rad == Approx(c.expected_turn_rad).margin(0.05));
    CHECK(std::fabs(wrap_angle(sim.pose.yaw - c.target_rad)) <= 0.05 + 1e-9);
    CHECK(sim.accel_violations == 0);
  }
}

TEST_CASE("stop plan: brakes within the deceleration limit and ends reached at standstill") {
  MotionSim sim;
  REQUIRE(sim.set_up(6.0, 4.0, {1.0, 2.0, 0.0}));
  sim.velocity = {0.3, 0.4};
  Plan plan;
  plan.kind = PlanKind::stop;
  sim.planner.set_plan(plan);
  sim.run(100);
  CHECK(sim.planner.status().outcome == MotionOutcome::reached);
  CHECK(sim.velocity.linear_m_s == 0.0);
  CHECK(sim.velocity.angular_rad_s == 0.0);
  // 0.3 m/s at 0.5 m/s^2 needs 6 ticks; one more tick observes standstill.
  CHECK(sim.ticks == 7);
  CHECK(sim.accel_violations == 0);
}

TEST_CASE("an absurdly long plan budget reads as very long, not as already timed out") {
  // A finite timeout of 7e141 s (or the automatic one of a 1e300 rad turn) overflowed int64
  // nanoseconds: undefined behaviour, on x86 INT64_MIN, so the plan timed out on its first tick
  // (fuzz_motion_planner).
  MotionSim sim;
  REQUIRE(sim.set_up(4.0, 4.0, {2.0, 2.0, 0.0}));
  Plan given = full_turn(2.0 * kPi);
  given.timeout_s = 7e141;
  sim.planner.set_plan(given);
  for (int i = 0; i < 5; ++i) sim.step();
  CHECK(sim.planner.status().outcome == MotionOutcome::active);
  sim.planner.set_plan(full_turn(1e300));
  for (int i = 0; i < 5; ++i) sim.step();
  CHECK(sim.planner.status().outcome == MotionOutcome::active);
  CHECK(sim.planner.status().failure == MotionFailure::none);
}
