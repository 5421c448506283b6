// Path following of the motion planner, driven through a simulated unicycle.
#include <catch2/catch.hpp>
#include <cstring>

#include "test_motion_support.hpp"
#include "tests/refusal_check.hpp"

using namespace sae;
using namespace sae::algos;
using sae::test::MotionSim;

TEST_CASE("motion options: validation names the field, reserve refuses, bytes by hand") {
  MotionOptions o;
  REQUIRE(o.validate());
  o.horizon_s = -1.0;
  o.lookahead_m = 100.0;
  test::check_refusal_names(o.validate(), {"horizon_s = -1 s", "lookahead_m = 100 m"});
  MotionPlanner planner;
  CHECK_FALSE(planner.reserve(o));

  MotionOptions small;
  small.local_window_m = 1.0;  // arcs would leave the field
  CHECK(small.validate().message().find("local_window_m must be at least") != std::string::npos);

  // 4096 waypoints * (16 + 8) bytes + two fields (obstacles, unobserved cells) of 80 * 80 cells
  // * (4 + 16) bytes + 640 beams * 16 bytes.
  MotionOptions d;
  CHECK(MotionPlanner::bytes_required(d) == 4096u * 24u + 2u * 6400u * 20u + 640u * 16u);
}

TEST_CASE("straight path: reached within tolerance, limits held on every tick") {
  MotionSim sim;
  REQUIRE(sim.set_up(6.0, 4.0, {1.0, 2.0, 0.0}));
  sim.planner.set_plan(test::make_path_plan(test::straight_path({1.0, 2.0}, {4.0, 2.0})));
  REQUIRE(sim.planner.status().outcome == MotionOutcome::active);
  CHECK(sim.planner.status().timeout_s == Approx(20.0 + 3.0 / 0.1));
  const std::size_t ticks = sim.run(400);
  const MotionStatus& st = sim.planner.status();
  CHECK(st.outcome == MotionOutcome::reached);
  CHECK(st.failure == MotionFailure::none);
  CHECK(distance(sim.pose.position(), {4.0, 2.0}) <= 0.10 + 0.01);
  CHECK(std::fabs(sim.pose.y - 2.0) < 0.03);  // no weaving on a straight line
  // 3 m at <= 0.3 m/s takes at least 10 s; the slowdown near the goal adds a few seconds.
  CHECK(ticks >= 100);
  CHECK(ticks <= 160);
  CHECK(sim.limit_violations == 0);
  CHECK(sim.accel_violations == 0);
  CHECK(st.emergency_stops == 0);
  CHECK(st.previous.outcome == MotionOutcome::reached);
  CHECK(st.previous.plan_id == 1);
  CHECK(st.previous.planner_id == 7);

  // After the end the planner brakes within the deceleration limit down to standstill.
  for (int i = 0; i < 20; ++i) sim.step();
  CHECK(sim.velocity.linear_m_s == 0.0);
  CHECK(sim.velocity.angular_rad_s == 0.0);
  CHECK(sim.accel_violations == 0);
  CHECK(sim.planner.status().mode == MotionMode::idle);
}

TEST_CASE("straight path with a final yaw: turns in place to it at the rotation rate") {
  MotionSim sim;
  REQUIRE(sim.set_up(6.0, 4.0, {1.0, 2.0, 0.0}));
  Plan plan = test::make_path_plan(test::straight_path({1.0, 2.0}, {3.0, 2.0}));
  plan.final_yaw_rad = 0.5 * kPi;
  sim.planner.set_plan(plan);
  bool saw_final_rotation = false;
  double max_final_rate = 0.0;
  while (sim.planner.status().outcome == MotionOutcome::active && sim.ticks < 400) {
    const hal::VelocityCommand c = sim.step();
    if (sim.planner.status().mode == MotionMode::final_rotation) {
      saw_final_rotation = true;
      max_final_rate = std::max(max_final_rate, std::fabs(c.angular_rad_s));
    }
  }
  CHECK(sim.planner.status().outcome == MotionOutcome::reached);
  CHECK(saw_final_rotation);
  CHECK(max_final_rate <= 0.5 + 1e-9);
  CHECK(std::fabs(wrap_angle(sim.pose.yaw - 0.5 * kPi)) <= 0.05 + 1e-9);
  CHECK(distance(sim.pose.position(), {3.0, 2.0}) <= 0.12);
  CHECK(sim.accel_violations == 0);
}

namespace {
// Two rooms split by a wall at x in [2.0, 2.1] with a door centred at y = 3 (0.8 m: y in
// [2.6, 3.4]); outer walls.
algos::OccupancyGrid doorway_world(double door_m = 0.8) {
  algos::OccupancyGrid g = test::make_free_grid(5.0, 5.0, 0.05);
  test::fill_box(g, 0.0, 0.0, 5.0, 0.1);
  test::fill_box(g, 0.0, 4.9, 5.0, 5.0);
  test::fill_box(g, 0.0, 0.0, 0.1, 5.0);
  test::fill_box(g, 4.9, 0.0, 5.0, 5.0);
  test::fill_box(g, 2.0, 0.0, 2.1, 3.0 - 0.5 * door_m);
  test::fill_box(g, 2.0, 3.0 + 0.5 * door_m, 2.1, 5.0);
  return g;
}

std::vector<Point2> l_path() {
  std::vector<Point2> p = test::straight_path({1.0, 1.0}, {1.0, 3.0});
  const std::vector<Point2> leg = test::straight_path({1.0, 3.0}, {3.5, 3.0});
  p.insert(p.end(), leg.begin() + 1, leg.end());
  return p;
}
}  // namespace

TEST_CASE("L-shaped path through a doorway: reached without touching occupied cells") {
  // 0.8 m door, and 0.6 m (0.08 m either side of the inflated 0.44 m footprint).
  const double door_m = GENERATE(0.8, 0.6);
  INFO("door " << door_m << " m");
  MotionSim sim;
  sim.grid = doorway_world(door_m);
  REQUIRE(sim.planner.reserve(MotionOptions{}));
  sim.pose = {1.0, 1.0, 0.5 * kPi};
  sim.planner.set_plan(test::make_path_plan(l_path()));
  bool passed_door = false;
  while (sim.planner.status().outcome == MotionOutcome::active && sim.ticks < 600) {
    sim.step();
    if (sim.pose.x > 2.2) passed_door = true;
  }
  const MotionStatus& st = sim.planner.status();
  CHECK(st.outcome == MotionOutcome::reached);
  CHECK(passed_door);
  CHECK(distance(sim.pose.position(), {3.5, 3.0}) <= 0.11);
  // The footprint (0.17 m disc) never overlapped an occupied cell square.
  CHECK(sim.min_clearance_m >= 0.17);
  CHECK(sim.limit_violations == 0);
  CHECK(sim.accel_violations == 0);
  CHECK(st.emergency_stops == 0);
}

TEST_CASE("a heading error above 60 degrees turns in place before driving") {
  MotionSim sim;
  REQUIRE(sim.set_up(6.0, 4.0, {1.0, 2.0, kPi}));  // facing away from the path
  sim.planner.set_plan(test::make_path_plan(test::straight_path({1.0, 2.0}, {3.0, 2.0})));
  sim.step();
  CHECK(sim.planner.status().mode == MotionMode::turning_to_path);
  int turning_ticks = 0;
  double max_speed_while_turning = 0.0;
  while (sim.planner.status().outcome == MotionOutcome::active && sim.ticks < 400) {
    const hal::VelocityCommand c = sim.step();
    if (sim.planner.status().mode == MotionMode::turning_to_path) {
      ++turning_ticks;
      max_speed_while_turning = std::max(max_speed_while_turning, std::fabs(c.linear_m_s));
    }
  }
  CHECK(sim.planner.status().outcome == MotionOutcome::reached);
  // Turning pi at 0.5 rad/s takes >= 6.3 s; in place means no forward speed meanwhile.
  CHECK(turning_ticks >= 50);
  CHECK(max_speed_while_turning == 0.0);
  CHECK(sim.accel_violations == 0);
}

TEST_CASE("same inputs give bit-identical commands") {
  auto run_once = []() {
    MotionSim sim;
    sim.grid = doorway_world();
    (void)sim.planner.reserve(MotionOptions{});
    sim.pose = {1.0, 1.0, 0.5 * kPi};
    sim.planner.set_plan(test::make_path_plan(l_path()));
    sim.run(600);
    return sim.commands;
  };
  const auto a = run_once();
  const auto b = run_once();
  REQUIRE(a.size() == b.size());
  REQUIRE(a.size() > 50);
  bool identical = true;
  for (std::size_t i = 0; i < a.size(); ++i) {
    identical = identical && std::memcmp(&a[i], &b[i], sizeof(a[i])) == 0;
  }
  CHECK(identical);
}

TEST_CASE("slipping wheels: the automatic timeout scales with path length") {
  MotionSim sim;
  REQUIRE(sim.set_up(6.0, 4.0, {1.0, 2.0, 0.0}));
  sim.slip = 0.2;  // moves, so progress is made, but far too slowly
  sim.planner.set_plan(test::make_path_plan(test::straight_path({1.0, 2.0}, {5.0, 2.0})));
  const double expected_timeout_s = 20.0 + 4.0 / 0.1;
  CHECK(sim.planner.status().timeout_s == Approx(expected_timeout_s));
  sim.run(2000);
  const MotionStatus& st = sim.planner.status();
  CHECK(st.outcome == MotionOutcome::failed_timeout);
  CHECK(st.failure == MotionFailure::timeout);
  CHECK(st.elapsed_s > expected_timeout_s);
  CHECK(st.elapsed_s <= expected_timeout_s + 0.1 + 1e-9);
  CHECK(sim.pose.x > 1.3);  // it did move
  CHECK(sim.accel_violations == 0);
}

TEST_CASE("an explicit plan timeout wins over the automatic one") {
  MotionSim sim;
  REQUIRE(sim.set_up(6.0, 4.0, {1.0, 2.0, 0.0}));
  Plan plan = test::make_path_plan(test::straight_path({1.0, 2.0}, {5.0, 2.0}));
  plan.timeout_s = 3.0;
  sim.planner.set_plan(plan);
  sim.run(2000);
  CHECK(sim.planner.status().outcome == MotionOutcome::failed_timeout);
  CHECK(sim.planner.status().elapsed_s == Approx(3.1));
}

namespace {
// Wheels that do not turn, on a 4 m straight plan from (1, 2) in a free 6 m x 4 m room.
void start_stuck_on_straight_path(MotionSim& sim) {
  sim.grid = test::make_free_grid(6.0, 4.0, 0.05);
  REQUIRE(sim.planner.reserve(MotionOptions{}));
  sim.pose = {1.0, 2.0, 0.0};
  sim.stuck = true;
  sim.planner.set_plan(test::make_path_plan(test::straight_path({1.0, 2.0}, {5.0, 2.0})));
}
}  // namespace

TEST_CASE("stuck wheels on a path: no progress after the window, not a timeout") {
  MotionSim sim;
  start_stuck_on_straight_path(sim);
  sim.run(2000);
  const MotionStatus& st = sim.planner.status();
  CHECK(st.outcome == MotionOutcome::failed_no_progress);
  CHECK(st.failure == MotionFailure::no_progress);
  // First tick strictly past the 15 s window.
  CHECK(st.elapsed_s == Approx(15.1));
}

TEST_CASE("a hold by the engine is not counted against the plan's progress window or timeout") {
  MotionSim sim;
  start_stuck_on_straight_path(sim);
  sim.run(100);  // 10 s without progress
  REQUIRE(sim.planner.status().outcome == MotionOutcome::active);
  // The engine held the base for 30 s without calling update() (a zero-velocity hold).
  sim.now_ns += hal::from_seconds(30.0);
  sim.planner.hold_clock(hal::from_seconds(30.0));
  sim.run(2000);
  const MotionStatus& st = sim.planner.status();
  CHECK(st.outcome == MotionOutcome::failed_no_progress);
  // 15 s of the window ran outside the hold: the first tick past it is 15.1 s of planner time,
  // 45.1 s of clock time after the start, and elapsed_s counts only the planner's time.
  CHECK(st.elapsed_s == Approx(15.1));
}

TEST_CASE("new plan while active: the old one ends preempted, never failed; cancel -> cancelled") {
  MotionSim sim;
  REQUIRE(sim.set_up(6.0, 4.0, {1.0, 2.0, 0.0}));
  sim.planner.set_plan(test::make_path_plan(test::straight_path({1.0, 2.0}, {5.0, 2.0}), 11));
  for (int i = 0; i < 30; ++i) sim.step();
  REQUIRE(sim.planner.status().outcome == MotionOutcome::active);
  Plan second = test::make_path_plan(test::straight_path({1.0, 2.0}, {5.0, 2.0}), 12);
  sim.planner.set_plan(second);
  {
    const MotionStatus& st = sim.planner.status();
    CHECK(st.outcome == MotionOutcome::active);
    CHECK(st.plan_id == 12);
    CHECK(st.previous.plan_id == 11);
    CHECK(st.previous.outcome == MotionOutcome::preempted);
    CHECK(st.previous.failure == MotionFailure::none);
    CHECK(st.plans_ended == 1);
  }
  for (int i = 0; i < 10; ++i) sim.step();
  CHECK(sim.velocity.linear_m_s > 0.1);
  sim.planner.cancel();
  CHECK(sim.planner.status().outcome == MotionOutcome::cancelled);
  CHECK(sim.planner.status().previous.plan_id == 12);
  CHECK(sim.planner.status().previous.outcome == MotionOutcome::cancelled);
  // Cancel again: nothing active, nothing changes.
  sim.planner.cancel();
  CHECK(sim.planner.status().plans_ended == 2);
  // Braking: speed falls monotonically to zero at the deceleration limit.
  double last_v = sim.velocity.linear_m_s;
  for (int i = 0; i < 15; ++i) {
    sim.step();
    CHECK(sim.velocity.linear_m_s <= last_v);
    last_v = sim.velocity.linear_m_s;
  }
  CHECK(last_v == 0.0);
  CHECK(sim.accel_violations == 0);
}

TEST_CASE("invalid plans are rejected with a reason and never start") {
  MotionPlanner unreserved;
  unreserved.set_plan(test::make_path_plan(test::straight_path({0, 0}, {1, 0})));
  CHECK(unreserved.status().outcome == MotionOutcome::rejected);
  CHECK(unreserved.status().failure == MotionFailure::not_reserved);

  MotionOptions o;
  o.path_capacity = 8;
  MotionPlanner planner;
  REQUIRE(planner.reserve(o));

  Plan empty = test::make_path_plan({});
  planner.set_plan(empty);
  CHECK(planner.status().outcome == MotionOutcome::rejected);
  CHECK(planner.status().failure == MotionFailure::empty_path);

  // 9 waypoints for a capacity of 8: a defined outcome, not a silent cut.
  planner.set_plan(test::make_path_plan(test::straight_path({0, 0}, {0.4, 0})));
  CHECK(planner.status().failure == MotionFailure::path_capacity_exceeded);
  // 8 fit.
  planner.set_plan(test::make_path_plan(test::straight_path({0, 0}, {0.35, 0})));
  CHECK(planner.status().outcome == MotionOutcome::active);
  CHECK(planner.plan().path.size() == 8);

  Plan nan_point = test::make_path_plan({{0, 0}, {std::nan(""), 1.0}});
  planner.set_plan(nan_point);
  CHECK(planner.status().failure == MotionFailure::invalid_plan_value);
  // The plan that was active when the bad one came is preempted, not failed.
  CHECK(planner.status().plans_ended >= 3);

  // Finite but absurd: at 1e15 m a 5 cm step no longer changes an arc length, and the path
  // scan once looped forever on such a plan (fuzz_motion_planner found it).
  Plan far_point = test::make_path_plan({{0, 0}, {1.0e15, 1.0}});
  planner.set_plan(far_point);
  CHECK(planner.status().failure == MotionFailure::invalid_plan_value);
  Plan just_inside = test::make_path_plan({{0, 0}, {-1.0e6, 1.0e6}});
  planner.set_plan(just_inside);
  CHECK(planner.status().outcome == MotionOutcome::active);

  Plan yawless;
  yawless.kind = PlanKind::rotate_to_yaw;
  planner.set_plan(yawless);
  CHECK(planner.status().failure == MotionFailure::invalid_plan_value);

  Plan bad_tolerance;
  bad_tolerance.kind = PlanKind::stop;
  bad_tolerance.position_tolerance_m = -1.0;
  planner.set_plan(bad_tolerance);
  CHECK(planner.status().outcome == MotionOutcome::rejected);
}

TEST_CASE("invalid tick input: stand still and count it") {
  MotionSim sim;
  REQUIRE(sim.set_up(6.0, 4.0, {1.0, 2.0, 0.0}));
  sim.planner.set_plan(test::make_path_plan(test::straight_path({1.0, 2.0}, {5.0, 2.0})));
  for (int i = 0; i < 5; ++i) sim.step();
  algos::MotionInput in;
  in.now_ns = sim.now_ns;
  in.pose = {std::nan(""), 2.0, 0.0};
  in.limits = sim.limits;
  hal::VelocityCommand c = sim.planner.update(in);
  CHECK(c.linear_m_s == 0.0);
  CHECK(c.angular_rad_s == 0.0);
  in.pose = sim.pose;
  in.limits.max_linear_accel_m_s2 = 0.0;  // a base that reports no acceleration limit
  c = sim.planner.update(in);
  CHECK(c.linear_m_s == 0.0);
  // A scan with more beams than reserved for.
  MotionOptions few_beams;
  few_beams.max_scan_beams = 100;
  MotionPlanner small;
  REQUIRE(small.reserve(few_beams));
  in.limits = sim.limits;
  in.ranges_m = sim.ranges.data();
  in.scan_geometry = &sim.geometry;  // 160 beams
  c = small.update(in);
  CHECK(c.linear_m_s == 0.0);
  CHECK(small.status().invalid_input_ticks == 1);
  CHECK(sim.planner.status().invalid_input_ticks == 2);
  CHECK(sim.planner.status().outcome == MotionOutcome::active);
}
