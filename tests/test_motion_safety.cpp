// Collision safety, blocked handling and the local clearance field of the motion planner.
#include <catch2/catch.hpp>

#include "hal/support/random.hpp"
#include "test_motion_support.hpp"

using namespace sae;
using namespace sae::algos;
using sae::test::MotionSim;

namespace {
// A 1.2 m wide corridor along x at y in [1.4, 2.6] (walls in the map snapshot).
algos::OccupancyGrid corridor_world() {
  algos::OccupancyGrid g = test::make_free_grid(8.0, 4.0, 0.05);
  test::fill_box(g, 0.0, 1.3, 8.0, 1.4);
  test::fill_box(g, 0.0, 2.6, 8.0, 2.7);
  return g;
}

// `sim` in the corridor at (0.5, 2.0) facing +x, the planner reserved with the default options
// and following the centre line to x = 6 m.
void start_down_corridor(MotionSim& sim) {
  sim.grid = corridor_world();
  REQUIRE(sim.planner.reserve(MotionOptions{}));
  sim.pose = {0.5, 2.0, 0.0};
  sim.planner.set_plan(test::make_path_plan(test::straight_path({0.5, 2.0}, {6.0, 2.0})));
}
}  // namespace

TEST_CASE("an obstacle appearing in the live scan stops the robot; recovery fails -> blocked") {
  MotionSim sim;
  start_down_corridor(sim);
  // Drive until x >= 1.0 at full speed, then a door closes across the whole corridor at x = 2.0.
  while (sim.pose.x < 1.0 && sim.ticks < 200) sim.step();
  REQUIRE(sim.velocity.linear_m_s > 0.25);
  sim.live.push_back({{2.0, 1.35}, {2.0, 2.65}});
  bool saw_recovery_rotation = false, saw_backoff = false, stopped_before_wall = false;
  while (sim.planner.status().outcome == MotionOutcome::active && sim.ticks < 1500) {
    sim.step();
    const MotionMode mode = sim.planner.status().mode;
    if (mode == MotionMode::recovery_rotation) saw_recovery_rotation = true;
    if (mode == MotionMode::recovery_backoff) saw_backoff = true;
    if (sim.velocity.linear_m_s == 0.0 && sim.pose.x < 2.0) stopped_before_wall = true;
  }
  const MotionStatus& st = sim.planner.status();
  CHECK(st.outcome == MotionOutcome::failed_blocked);
  CHECK(st.failure == MotionFailure::no_admissible_trajectory);
  CHECK(st.recovery_stage == 2);
  CHECK(saw_recovery_rotation);
  CHECK(saw_backoff);
  CHECK(stopped_before_wall);
  // Never touched the door: centre stayed farther than the footprint radius from it.
  CHECK(test::point_segment_distance(sim.pose.position(), {2.0, 1.35}, {2.0, 2.65}) > 0.17);
  CHECK(sim.min_clearance_m > 0.17);
  CHECK(sim.pose.x < 2.0 - 0.17);
  CHECK(st.emergency_stops == 0);  // seen 1 m ahead: ordinary braking sufficed
  CHECK(sim.accel_violations == 0);
  CHECK(sim.limit_violations == 0);
}

TEST_CASE("an obstacle closer than the stopping distance: the guard cuts speed at once") {
  MotionSim sim;
  start_down_corridor(sim);
  while (sim.velocity.linear_m_s < 0.29 && sim.ticks < 200) sim.step();
  REQUIRE(sim.velocity.linear_m_s >= 0.29);
  // A person steps in 0.25 m ahead of the base centre: stopping from 0.3 m/s needs
  // 0.3 * 0.1 + 0.3^2 / (2 * 0.5) = 0.12 m, contact is at 0.17 + 0.03 = 0.20 m.
  const double x_person = sim.pose.x + 0.25;
  sim.live.push_back({{x_person, 1.8}, {x_person, 2.2}});
  const hal::VelocityCommand first = sim.step();
  CHECK(first.linear_m_s < 0.3 - 0.05);  // faster than the deceleration limit
  CHECK(sim.planner.status().emergency_stops >= 1);
  bool stood = false;
  for (int i = 0; i < 10; ++i) {
    sim.step();
    stood = stood || sim.velocity.linear_m_s == 0.0;
  }
  CHECK(stood);
  for (int i = 0; i < 50; ++i) sim.step();  // recoveries may follow; contact never
  CHECK(sim.min_clearance_m > 0.17);
}

TEST_CASE("a small live obstacle on the path is driven around") {
  MotionSim sim;
  // A 2.4 m wide room: (a 1.2 m corridor leaves 0.5 m beside the box, 6 cm more than the
  // inflated footprint needs; that squeeze is left to the global planner).
  sim.grid = test::make_free_grid(8.0, 4.0, 0.05);
  test::fill_box(sim.grid, 0.0, 0.7, 8.0, 0.8);
  test::fill_box(sim.grid, 0.0, 3.2, 8.0, 3.3);
  REQUIRE(sim.planner.reserve(MotionOptions{}));
  sim.pose = {0.5, 2.0, 0.0};
  // A 0.2 m box on the path centre line; the corridor leaves 0.4 m either side of it.
  sim.live.push_back({{2.5, 1.9}, {2.5, 2.1}});
  sim.live.push_back({{2.5, 2.1}, {2.7, 2.1}});
  sim.live.push_back({{2.7, 2.1}, {2.7, 1.9}});
  sim.live.push_back({{2.7, 1.9}, {2.5, 1.9}});
  sim.map_live = true;  // the snapshot remembers the box once the robot turns away from it
  sim.planner.set_plan(test::make_path_plan(test::straight_path({0.5, 2.0}, {4.5, 2.0})));
  sim.run(1000);
  INFO("outcome " << to_string(sim.planner.status().outcome) << " at x " << sim.pose.x);
  CHECK(sim.planner.status().outcome == MotionOutcome::reached);
  CHECK(sim.min_clearance_m > 0.17);
  CHECK(sim.accel_violations == 0);
}

TEST_CASE("without a way back, the backoff recovery is skipped and the plan fails blocked") {
  MotionSim sim;
  sim.grid = corridor_world();
  test::fill_box(sim.grid, 0.0, 1.3, 0.6, 2.7);  // dead end: its last cell centres at x = 0.575
  REQUIRE(sim.planner.reserve(MotionOptions{}));
  sim.pose = {0.85, 2.0, 0.0};
  // The robot creeps to about x = 1.1 - 0.22; reversing 0.15 m from there would bring it within
  // 0.17 + 0.05 m of the dead end, so the backoff must be refused.
  sim.live.push_back({{1.1, 1.35}, {1.1, 2.65}});
  sim.planner.set_plan(test::make_path_plan(test::straight_path({0.85, 2.0}, {4.0, 2.0})));
  bool saw_backoff = false;
  while (sim.planner.status().outcome == MotionOutcome::active && sim.ticks < 1000) {
    sim.step();
    if (sim.planner.status().mode == MotionMode::recovery_backoff) saw_backoff = true;
  }
  CHECK(sim.planner.status().outcome == MotionOutcome::failed_blocked);
  CHECK(sim.planner.status().recovery_stage == 1);
  CHECK_FALSE(saw_backoff);
  CHECK(sim.min_clearance_m > 0.17);
}

TEST_CASE("pinned inside the inflation, a backoff that gets no closer is allowed") {
  MotionSim sim;
  sim.grid = corridor_world();
  REQUIRE(sim.planner.reserve(MotionOptions{}));
  // 0.18 m from the upper wall (lower face y = 2.6): inside the inflated footprint (0.17 +
  // 0.05 m), as drift can draw a wall into it. A door 0.28 m ahead blocks the way on. The first
  // recovery turns left, toward the wall, so backing off from there moves away from it.
  sim.pose = {1.5, 2.42, 0.0};
  sim.live.push_back({{1.78, 1.35}, {1.78, 2.65}});
  sim.planner.set_plan(test::make_path_plan(test::straight_path({1.5, 2.42}, {4.0, 2.42})));
  bool saw_backoff = false;
  double backoff_start_x = 0.0, min_x = sim.pose.x;
  while (sim.planner.status().outcome == MotionOutcome::active && sim.ticks < 1000) {
    sim.step();
    if (sim.planner.status().mode == MotionMode::recovery_backoff && !saw_backoff) {
      saw_backoff = true;
      backoff_start_x = sim.pose.x;
    }
    min_x = std::min(min_x, sim.pose.x);
  }
  // Reversing away from the wall: allowed (with the inflated footprint as the only bound it was
  // refused, and the robot could never leave).
  CHECK(saw_backoff);
  CHECK(min_x < backoff_start_x - 0.1);
  CHECK(sim.min_clearance_m > 0.17);
}

namespace {
// The turtlebot3_world contact (sae issue 3) on a hand-built grid: the robot stands south-west of
// a 0.375 x 0.325 m pillar whose cells nobody has looked at (unknown in the snapshot; only the
// live scan can see the pillar, and only inside its 60-degree field of view). The path bends
// left around the pillar's south-east corner 0.255 m from its east face, so following the path
// exactly keeps 0.085 m of clearance. Returns the run's smallest clearance between the base
// centre and the pillar.
struct PillarRun {
  double min_clearance_m = 0.0;
  MotionOutcome outcome = MotionOutcome::idle;
  std::size_t unobserved_stop_ticks = 0;
};
PillarRun run_past_unseen_pillar(double unobserved_margin_m) {
  MotionSim sim;
  sim.grid = test::make_free_grid(4.0, 3.0, 0.05);
  // The unknown patch: the pillar and 0.075 m around it (beyond that the cells were seen free).
  for (int y = 0; y < sim.grid.height(); ++y)
    for (int x = 0; x < sim.grid.width(); ++x) {
      const Point2 c = sim.grid.center_of({x, y});
      if (c.x > 1.625 && c.x < 2.15 && c.y > 0.8 && c.y < 1.275)
        sim.grid.set_log_odds({x, y}, 0.0f);
    }
  const Point2 a{1.7, 0.875}, b{2.075, 0.875}, c{2.075, 1.2}, d{1.7, 1.2};
  sim.live = {{a, b}, {b, c}, {c, d}, {d, a}};
  sim.map_live = true;  // what the scan sees enters the snapshot, as the engine's mapping does
  MotionOptions options;
  options.unobserved_margin_m = unobserved_margin_m;
  REQUIRE(sim.planner.reserve(options));
  // Heading 0.7 rad: the pillar's south-east corner lies 55 degrees to the left, outside the view.
  sim.pose = {1.98, 0.53, 0.7};
  std::vector<Point2> path = test::straight_path({1.98, 0.53}, {2.33, 0.76});
  for (const std::vector<Point2>& leg : {test::straight_path({2.33, 0.76}, {2.33, 1.46}),
                                         test::straight_path({2.33, 1.46}, {2.4, 2.2})})
    path.insert(path.end(), leg.begin() + 1, leg.end());
  sim.planner.set_plan(test::make_path_plan(path));
  PillarRun result;
  while (sim.planner.status().outcome == MotionOutcome::active && sim.ticks < 600) {
    sim.step();
    if (sim.planner.status().unobserved_stops > 0) ++result.unobserved_stop_ticks;
  }
  result.min_clearance_m = sim.min_clearance_m;
  result.outcome = sim.planner.status().outcome;
  return result;
}
}  // namespace

TEST_CASE("an arc never sweeps the footprint into unobserved space beside the robot") {
  // Without the unobserved-space check (the old planner) the arc toward the carrot cuts the corner
  // and brushes the unseen pillar: this is the reproduction.
  const PillarRun unchecked = run_past_unseen_pillar(-1.0);
  CHECK(unchecked.min_clearance_m < 0.17);
  CHECK(unchecked.unobserved_stop_ticks == 0);
  // With it, arcs that would move the footprint into the unknown patch stop short of it, so the
  // robot keeps off the pillar (centre farther than the 0.17 m radius) and still gets there.
  const PillarRun checked = run_past_unseen_pillar(0.0);
  INFO("outcome " << to_string(checked.outcome));
  CHECK(checked.outcome == MotionOutcome::reached);
  CHECK(checked.min_clearance_m > 0.17);
  CHECK(checked.unobserved_stop_ticks > 0);
}

TEST_CASE(
    "unobserved clearance: nothing behind is cleared, the live view clears beyond its blind "
    "range") {
  MotionSim sim;
  sim.grid = test::make_free_grid(4.0, 4.0, 0.05);
  // Unknown everywhere but a 0.4 m wide free strip along y = 2 (cell squares from y = 2.2 up and
  // from 1.8 down are unknown), plus one unknown cell in the strip just ahead of the robot.
  for (int y = 0; y < sim.grid.height(); ++y)
    for (int x = 0; x < sim.grid.width(); ++x)
      if (std::fabs(sim.grid.center_of({x, y}).y - 2.0) > 0.2) sim.grid.set_log_odds({x, y}, 0.0f);
  sim.grid.set_log_odds(sim.grid.cell_at({1.175, 2.025}), 0.0f);
  MotionOptions checked;
  checked.unobserved_margin_m = 0.0;  // the default, set here so the test states it
  REQUIRE(sim.planner.reserve(checked));
  sim.pose = {0.97, 2.0, 0.0};  // sensor at (1.07, 2.0), 60 degree view, blind below 0.1 m
  sim.step();                   // no plan: builds the fields only; open view, no returns
  // Behind the robot nothing clears the strip's edge.
  CHECK(sim.planner.unobserved_clearance_at({0.6, 2.0}) == Approx(0.2).margin(1e-9));
  // The cell [1.15, 1.2] x [2.0, 2.05] is 0.18 m from the base centre (outside the footprint) and
  // 0.08 m from the sensor: in the view but in its blind range, so still unobserved.
  CHECK(sim.planner.unobserved_clearance_at({1.175, 2.025}) == 0.0);
  // The edge cell [1.55, 1.6] x [2.2, 2.25] lies wholly inside the view (its corner (1.55, 2.25)
  // is at 27.5 deg, the outermost beam at 29.85 deg) and beyond the blind range: the open view (no
  // return within [0.1, 4] m) clears it. The nearest unobserved square to (1.575, 2.0) is then its
  // neighbour [1.5, 1.55] x [2.2, 2.25], whose corner (1.5, 2.25) is at 30.2 deg: hypot(0.025,
  // 0.2).
  CHECK(sim.planner.unobserved_clearance_at({1.575, 2.0}) ==
        Approx(std::hypot(0.025, 0.2)).margin(1e-9));
  // A wall 0.38 m ahead of the sensor hides everything behind it: the edge above is unobserved
  // again.
  sim.live.push_back({{1.45, 0.0}, {1.45, 4.0}});
  sim.step();
  CHECK(sim.planner.unobserved_clearance_at({1.575, 2.0}) == Approx(0.2).margin(1e-9));
  CHECK(sim.planner.unobserved_clearance_at({0.6, 2.0}) == Approx(0.2).margin(1e-9));
}

TEST_CASE("clearance field matches brute force over the occupied cells") {
  algos::OccupancyGrid grid = test::make_free_grid(6.0, 6.0, 0.05);
  Random random(42);
  std::vector<Point2> occupied;
  for (int i = 0; i < 60; ++i) {
    const int x = static_cast<int>(random.below(static_cast<std::uint64_t>(grid.width())));
    const int y = static_cast<int>(random.below(static_cast<std::uint64_t>(grid.height())));
    grid.set_log_odds({x, y}, 3.0f);
  }
  for (int y = 0; y < grid.height(); ++y)
    for (int x = 0; x < grid.width(); ++x)
      if (grid.state({x, y}) == CellState::occupied) occupied.push_back(grid.center_of({x, y}));
  MotionPlanner planner;
  REQUIRE(planner.reserve(MotionOptions{}));
  MotionInput in;
  in.now_ns = 1;
  in.pose = {3.0, 3.0, 0.0};
  in.limits = test::test_limits();
  in.grid = &grid;
  planner.update(in);
  double worst_over = 0.0, worst_under = 0.0, worst_near = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const Point2 q{random.uniform(1.6, 4.4), random.uniform(1.6, 4.4)};
    double truth = 1e9;
    for (const Point2& o : occupied) truth = std::min(truth, distance(q, o));
    const double field = planner.clearance_at(q);
    if (truth > 1.5) continue;  // beyond the field's reach the value is capped
    worst_over = std::max(worst_over, field - truth);
    worst_under = std::max(worst_under, truth - field);
    if (truth < 0.5) worst_near = std::max(worst_near, field - truth);
  }
  // The field only ever names a real site, so it can overestimate but never underestimate; the
  // overestimate is bounded by the one-site-per-cell rule (at most a cell diagonal).
  CHECK(worst_under < 1e-9);
  CHECK(worst_over <= 0.05 * std::sqrt(2.0));
  INFO("worst overestimate " << worst_over << " within 0.5 m " << worst_near);
  CHECK(worst_over < 0.02);
  CHECK(worst_near < 0.005);
}

TEST_CASE("scan endpoints are placed from the scan pose and the sensor mount") {
  const ScanGeometry geometry = test::test_geometry();
  std::vector<float> ranges(geometry.beam_count(), 0.0f);
  const std::size_t beam = 79;  // next to the optical axis
  ranges[beam] = 1.0f;
  MotionPlanner planner;
  REQUIRE(planner.reserve(MotionOptions{}));
  const Pose2 scan_pose{1.0, 0.0, 0.5 * kPi};  // the robot has moved on since the scan
  MotionInput in;
  in.now_ns = 1;
  in.pose = {0.0, 0.0, 0.0};
  in.limits = test::test_limits();
  in.ranges_m = ranges.data();
  in.scan_geometry = &geometry;
  in.scan_pose = &scan_pose;
  planner.update(in);
  // By hand: mount 0.1 m ahead, beam ~along the axis, 1 m: ~1.1 m along +y from (1, 0).
  const double b = geometry.bearing_rad(beam);
  const Point2 expected = scan_pose.transform({0.1 + std::cos(b), std::sin(b)});
  CHECK(expected.x == Approx(1.0 - std::sin(b)));
  CHECK(expected.y == Approx(1.1).margin(1e-4));
  CHECK(planner.clearance_at(expected) < 1e-9);
  // Placed from the current pose instead, it would sit near (1.1, 0).
  CHECK(planner.clearance_at({1.1, 0.0}) > 1.0);
}

TEST_CASE("without a plan the planner is idle and brakes whatever the base does") {
  MotionSim sim;
  REQUIRE(sim.set_up(6.0, 4.0, {1.0, 2.0, 0.0}));
  sim.velocity = {0.2, -0.3};
  CHECK(sim.planner.status().outcome == MotionOutcome::idle);
  for (int i = 0; i < 6; ++i) sim.step();
  CHECK(sim.velocity.linear_m_s == 0.0);
  CHECK(sim.velocity.angular_rad_s == 0.0);
  CHECK(sim.planner.status().outcome == MotionOutcome::idle);
  CHECK(sim.planner.status().mode == MotionMode::idle);
  CHECK(sim.accel_violations == 0);
}
