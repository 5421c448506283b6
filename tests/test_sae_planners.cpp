// Tests of the SAE building blocks: the lighthouse registry, the LH-ALC trigger schedule and the
// GGS planner, against hand-worked values.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/costmap.hpp"
#include "fsm/missions/sae_options.hpp"
#include "fsm/planners/ggs_planner.hpp"
#include "fsm/planners/lh_alc_planner.hpp"
#include "fsm/planners/lighthouses.hpp"
#include "tests/test_planning_grids.hpp"

using namespace sae;
using namespace sae::fsm;

namespace {
FixedVector<SnapshotKeyframe> keyframes_of(std::initializer_list<SnapshotKeyframe> list) {
  FixedVector<SnapshotKeyframe> out(64);
  for (const auto& k : list) out.push_back(k);
  return out;
}
SnapshotKeyframe kf(std::uint32_t id, double x, double y, std::int32_t score = -1) {
  SnapshotKeyframe k;
  k.id = id;
  k.pose = {x, y, 0.0};
  k.view_score = score;
  return k;
}
}  // namespace

TEST_CASE("lighthouse registry: position is the mean of its rotation keyframes and follows them") {
  LighthouseRegistry r;
  LighthouseOptions o;
  o.max_lighthouses = 2;
  o.max_keyframes_per_lighthouse = 3;
  REQUIRE(r.reserve(o));
  auto kfs = keyframes_of({kf(0, 0.0, 0.0), kf(1, 0.2, 0.0), kf(2, 0.2, 0.4), kf(3, 3.0, 1.0),
                           kf(4, 3.2, 1.0), kf(5, 3.0, 1.2), kf(6, 3.2, 1.2)});
  // Home: every keyframe up to id 2 (after_id -1 takes all, so give a list holding only 0..2).
  auto home_list = keyframes_of({kf(0, 0.0, 0.0), kf(1, 0.2, 0.0), kf(2, 0.2, 0.4)});
  std::size_t index = 9;
  CHECK(r.add(home_list, -1, {9, 9}, 1.0, &index) == LighthouseAddResult::added);
  CHECK(index == 0);
  CHECK(r[0].position.x == Approx(0.4 / 3.0));
  CHECK(r[0].position.y == Approx(0.4 / 3.0));
  // Second: the keyframes after id 2; capacity 3 drops the fourth.
  CHECK(r.add(kfs, 2, {9, 9}, 2.0, &index) == LighthouseAddResult::added);
  CHECK(index == 1);
  CHECK(r[1].keyframe_count == 3);
  CHECK(r[1].keyframes_dropped == 1);
  CHECK(r.keyframe_id(1, 0) == 3);
  CHECK(r.keyframe_id(1, 2) == 5);
  CHECK(r[1].position.x == Approx((3.0 + 3.2 + 3.0) / 3.0));
  CHECK(r[1].position.y == Approx((1.0 + 1.0 + 1.2) / 3.0));
  CHECK(r.add(kfs, 6, {9, 9}, 3.0) == LighthouseAddResult::capacity_reached);
  CHECK(r.adds_refused() == 1);

  // A loop closure moves keyframes 3..5 by (+1, -1): the lighthouse moves with them.
  for (std::size_t i = 3; i <= 5; ++i) {
    kfs[i].pose.x += 1.0;
    kfs[i].pose.y -= 1.0;
  }
  r.refresh(kfs);
  CHECK(r[1].position.x == Approx((3.0 + 3.2 + 3.0) / 3.0 + 1.0));
  CHECK(r[1].position.y == Approx((1.0 + 1.0 + 1.2) / 3.0 - 1.0));

  // Nearest (Euclidean) and spacing.
  const NearestLighthouse n = r.nearest({3.0, 0.0});
  REQUIRE(n.found);
  CHECK(n.index == 1);
  CHECK(n.distance_m == Approx(std::hypot(4.0666667 - 3.0, 0.0666667)).epsilon(1e-4));
  CHECK(r.nearest({3.0, 0.0}, 1).index == 0);
  CHECK(r.any_within({0.0, 0.0}, 0.2));
  CHECK_FALSE(r.any_within({1.5, 1.5}, 1.0));
  std::uint32_t ref = 0;
  REQUIRE(r.reference_keyframe(1, ref));
  CHECK(ref == 3);
  CHECK(r.connect(1, 0, 4.0));
  REQUIRE(r.connections().size() == 1);
  CHECK(r.connections()[0].from == 1);
  CHECK(r.connections()[0].to == 0);
  CHECK_FALSE(r.connect(1, 7, 4.0));
}

TEST_CASE("lighthouse registry: a rotation without keyframes is placed at the fallback") {
  LighthouseRegistry r;
  REQUIRE(r.reserve(LighthouseOptions{}));
  auto kfs = keyframes_of({kf(0, 0.0, 0.0)});
  CHECK(r.add(kfs, 0, {1.5, -2.0}, 0.0) == LighthouseAddResult::added_fallback);
  CHECK(r[0].position.x == 1.5);
  CHECK(r[0].position.y == -2.0);
  std::uint32_t ref = 0;
  CHECK_FALSE(r.reference_keyframe(0, ref));
  CHECK(find_keyframe(kfs, 0) == 0);
  CHECK(find_keyframe(kfs, 5) == -1);
}

namespace {
// An LH-ALC planner started at `start_s`, an empty lighthouse registry and a snapshot holding
// `first` (room for 8 keyframes): the LH-ALC cases' common start.
struct AlcBench {
  LhAlcPlanner planner;
  LighthouseRegistry registry;
  WorldSnapshot snapshot;
  AlcBench(const LhAlcOptions& options, double start_s, const SnapshotKeyframe& first) {
    planner.configure(options);
    planner.start(start_s);
    REQUIRE(registry.reserve(LighthouseOptions{}));
    snapshot.keyframes.reserve_capacity(8);
    snapshot.keyframes.push_back(first);
  }
};
}  // namespace

TEST_CASE("LH-ALC timer fires at T0, then gamma*T0 after the previous trigger") {
  LhAlcOptions o;
  o.T0_s = 100.0;
  o.gamma = 1.5;
  AlcBench bench(o, 10.0, kf(0, 0, 0));
  auto& [p, r, s] = bench;
  s.sequence = 1;
  // No lighthouse: nothing to revisit even when due.
  CHECK(p.evaluate(s, 200.0, r, false, 0).trigger == AlcTrigger::none);
  REQUIRE(r.add(s.keyframes, -1, {0, 0}, 0.0) == LighthouseAddResult::added);
  CHECK(p.evaluate(s, 109.9, r, false, 0).trigger == AlcTrigger::none);
  CHECK(p.evaluate(s, 110.0, r, false, 0).trigger == AlcTrigger::timer);
  p.accept(AlcTrigger::timer, 112.0);
  CHECK(p.next_timer_deadline_s() == Approx(262.0));
  CHECK(p.evaluate(s, 261.9, r, false, 0).trigger == AlcTrigger::none);
  CHECK(p.evaluate(s, 262.0, r, false, 0).trigger == AlcTrigger::timer);
  p.accept(AlcTrigger::timer, 262.0);
  CHECK(p.next_timer_deadline_s() == Approx(262.0 + 225.0));
  CHECK(p.statistics().timer == 2);
}

TEST_CASE("LH-ALC uncertainty: above threshold against the requested reference; NaN never") {
  LhAlcOptions o;
  o.uncertainty_threshold_m2 = 0.25;
  o.uncertainty_rearm_fraction = 0.5;
  o.min_uncertainty_interval_s = 30.0;
  AlcBench bench(o, 0.0, kf(0, 0, 0));
  auto& [p, r, s] = bench;
  REQUIRE(r.add(s.keyframes, -1, {0, 0}, 0.0) == LighthouseAddResult::added);
  s.uncertainty_reference_id = 0;
  s.relative_position_variance_m2 = std::numeric_limits<double>::quiet_NaN();
  CHECK(p.evaluate(s, 10.0, r, true, 0).trigger == AlcTrigger::none);
  s.relative_position_variance_m2 = 0.25;  // not above
  CHECK(p.evaluate(s, 10.0, r, true, 0).trigger == AlcTrigger::none);
  s.relative_position_variance_m2 = 0.26;
  CHECK(p.evaluate(s, 10.0, r, false, 0).trigger == AlcTrigger::none);  // no reference asked
  CHECK(p.evaluate(s, 10.0, r, true, 7).trigger == AlcTrigger::none);   // another reference
  CHECK(p.evaluate(s, 10.0, r, true, 0).trigger == AlcTrigger::uncertainty);
  p.accept(AlcTrigger::uncertainty, 10.0);
  // Still high after the revisit (no loop closure): not re-armed, however long it stays high.
  CHECK(p.evaluate(s, 100.0, r, true, 0).trigger == AlcTrigger::none);
  s.relative_position_variance_m2 = 0.13;  // above half the threshold: still not re-armed
  CHECK(p.evaluate(s, 15.0, r, true, 0).trigger == AlcTrigger::none);
  s.relative_position_variance_m2 = 0.3;
  CHECK(p.evaluate(s, 100.0, r, true, 0).trigger == AlcTrigger::none);
  s.relative_position_variance_m2 = 0.125;  // half the threshold: re-armed
  CHECK(p.evaluate(s, 20.0, r, true, 0).trigger == AlcTrigger::none);
  s.relative_position_variance_m2 = 0.3;
  CHECK(p.evaluate(s, 39.9, r, true, 0).trigger == AlcTrigger::none);  // rate limit
  CHECK(p.evaluate(s, 40.0, r, true, 0).trigger == AlcTrigger::uncertainty);
  s.relative_position_variance_m2 = std::numeric_limits<double>::infinity();
  CHECK(p.evaluate(s, 50.0, r, true, 0).trigger == AlcTrigger::none);
}

TEST_CASE("LH-ALC view score: only new keyframes above the threshold, spacing respected") {
  LhAlcOptions o;
  o.view_score_threshold = 300;
  o.lighthouse_spacing_m = 1.0;
  AlcBench bench(o, 0.0, kf(0, 0, 0, 900));
  auto& [p, r, s] = bench;
  REQUIRE(r.add(s.keyframes, -1, {0, 0}, 0.0) == LighthouseAddResult::added);
  p.mark_seen(s);
  CHECK(p.evaluate(s, 1.0, r, false, 0).trigger == AlcTrigger::none);  // id 0 already seen
  s.keyframes.push_back(kf(1, 2.0, 0, 300));                           // not above
  CHECK(p.evaluate(s, 1.0, r, false, 0).trigger == AlcTrigger::none);
  s.keyframes.push_back(kf(2, 0.9, 0, 301));  // within spacing of home
  CHECK(p.evaluate(s, 1.0, r, false, 0).trigger == AlcTrigger::none);
  CHECK(p.statistics().suppressed_by_spacing == 1);
  s.keyframes.push_back(kf(3, 1.1, 0, 301));
  const AlcDecision d = p.evaluate(s, 1.0, r, false, 0);
  CHECK(d.trigger == AlcTrigger::view_score);
  CHECK(d.keyframe_id == 3);
  CHECK(p.evaluate(s, 1.0, r, false, 0).trigger == AlcTrigger::none);  // consumed
  s.keyframes.push_back(kf(4, 2.5, 0, -1));  // not scored (no visual front-end)
  CHECK(p.evaluate(s, 1.0, r, false, 0).trigger == AlcTrigger::none);
}

TEST_CASE("LH-ALC loop-closure watch: during the rotation or within the window") {
  LhAlcOptions o;
  o.loop_closure_window_s = 10.0;
  LhAlcPlanner p;
  p.configure(o);
  LighthouseRegistry r;
  REQUIRE(r.reserve(LighthouseOptions{}));
  auto kfs = keyframes_of({kf(0, 0, 0)});
  REQUIRE(r.add(kfs, -1, {0, 0}, 0.0) == LighthouseAddResult::added);
  p.begin_watch(VisitKind::alc_timer, 0, 5, r);
  p.end_watch_rotation(100.0);
  p.update_watch(5, 110.0, r);
  CHECK(p.watch_pending());
  p.update_watch(6, 110.0, r);  // within 10 s after the rotation ended
  CHECK_FALSE(p.watch_pending());
  CHECK(p.statistics().with_loop_closure == 1);
  CHECK(r[0].revisits == 1);
  CHECK(r[0].revisits_with_loop_closure == 1);
  p.begin_watch(VisitKind::alc_uncertainty, 0, 6, r);
  p.end_watch_rotation(200.0);
  p.update_watch(6, 210.1, r);  // window passed without a closure
  CHECK_FALSE(p.watch_pending());
  p.update_watch(9, 211.0, r);
  CHECK(p.statistics().with_loop_closure == 1);
  CHECK(r[0].revisits == 2);
  CHECK(r[0].revisits_with_loop_closure == 1);
}

namespace {
// A free 8 m x 8 m grid at 0.1 m whose cell centres fall on multiples of 0.1 m.
struct GgsRig {
  algos::OccupancyGrid grid;
  algos::Costmap costmap;
  GgsPlanner planner;
  FixedVector<SnapshotKeyframe> keyframes{64};
  explicit GgsRig(double snap_radius_m = 0.3) {
    algos::OccupancyOptions go;
    go.resolution_m = 0.1;
    REQUIRE(grid.reserve(go, 100, 100, Point2{-2.05, -2.05}));
    for (std::size_t i = 0; i < grid.cell_count(); ++i)
      grid.set_log_odds(grid.cell_of_index(i), -2.0f);
    REQUIRE(costmap.reserve(algos::CostmapOptions{}, grid));
    GgsOptions o;
    o.vertex_skip_distance_m = 1.0;
    o.snap_radius_m = snap_radius_m;
    REQUIRE(planner.reserve(o, grid.cell_count()));
    // Hand-worked hull: A(0,0) B(4,0) C(4,4) D(0,4), E(2,-0.5) below AB, F(4.3,3.6) right of BC
    // and 0.5 m from C, G(2,2) inside. Counter-clockwise from the lowest: E B F C D A.
    const double pts[7][2] = {{0, 0}, {4, 0}, {4, 4}, {0, 4}, {2, -0.5}, {4.3, 3.6}, {2, 2}};
    for (std::uint32_t i = 0; i < 7; ++i) keyframes.push_back(kf(i, pts[i][0], pts[i][1]));
  }
};
void check_point(const Point2& p, double x, double y) {
  CHECK(p.x == Approx(x).margin(1e-9));
  CHECK(p.y == Approx(y).margin(1e-9));
}
}  // namespace

TEST_CASE(
    "GGS: hull vertices, skip, clockwise then anticlockwise from the vertex nearest the robot") {
  GgsRig rig;
  REQUIRE(rig.costmap.build(rig.grid) == algos::Costmap::BuildResult::built);
  std::uint64_t work = 0;
  REQUIRE(rig.planner.plan(rig.costmap, rig.keyframes, {0.5, 0.5}, work) == GgsOutcome::planned);
  const auto& v = rig.planner.vertices();
  REQUIRE(v.size() == 6);
  check_point(v[0].hull_point, 2, -0.5);                 // E
  check_point(v[2].hull_point, 4.3, 3.6);                // F
  CHECK(v[2].status == GgsVertexStatus::skipped_close);  // 0.5 m from C, kept before it
  CHECK(v[3].status == GgsVertexStatus::kept);
  // Start A (nearest to (0.5, 0.5)); clockwise A D C (F skipped) B E.
  const auto& route = rig.planner.route();
  REQUIRE(route.size() == 11);
  CHECK(rig.planner.clockwise_points() == 6);
  const double expected[11][2] = {{0, 0},    {0, 4}, {4, 4}, {4, 0}, {2, -0.5}, {0, 0},
                                  {2, -0.5}, {4, 0}, {4, 4}, {0, 4}, {0, 0}};
  for (std::size_t i = 0; i < 11; ++i) check_point(route[i], expected[i][0], expected[i][1]);
  CHECK(work > 0);
}

TEST_CASE("GGS: an unreachable vertex is left out; a vertex in an obstacle maps to a free cell") {
  GgsRig rig(0.3);
  // D (0, 4) walled in by a ring of occupied cells 0.5 m around it: unreachable.
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 100; ++x) {
      const Point2 c = rig.grid.center_of({x, y});
      const double d = distance(c, {0, 4});
      if (d >= 0.45 && d <= 0.6) rig.grid.set_log_odds({x, y}, 2.0f);
    }
  // B (4, 0) sits in an occupied cell: it maps to the nearest non-lethal cell.
  rig.grid.set_log_odds(rig.grid.cell_at({4.0, 0.0}), 2.0f);
  REQUIRE(rig.costmap.build(rig.grid) == algos::Costmap::BuildResult::built);
  std::uint64_t work = 0;
  REQUIRE(rig.planner.plan(rig.costmap, rig.keyframes, {0.5, 0.5}, work) == GgsOutcome::planned);
  const auto& v = rig.planner.vertices();
  CHECK(v[4].status == GgsVertexStatus::unreachable);  // D
  CHECK(v[1].status == GgsVertexStatus::kept);         // B
  // B maps to the nearest reachable cell with penalty <= 32 (half the 0.25 m gradient band past
  // the 0.22 m lethal radius: >= 0.345 m from the obstacle centre): on the 0.1 m grid the
  // nearest such centre is 0.1 * hypot(3, 2) = 0.3606 m away (hypot(3, 1) = 0.316 is too close).
  CHECK(distance(v[1].goal, {4, 0}) == Approx(0.1 * std::hypot(3.0, 2.0)).margin(1e-9));
  CHECK(rig.costmap.cost(rig.costmap.cell_at(v[1].goal)) <= 32);
  CHECK(rig.costmap.cost(rig.costmap.cell_at({4.3, 0.1})) > 32);
  CHECK_FALSE(rig.costmap.lethal(rig.costmap.cell_at(v[1].goal)));
  // A C B E A | E B C A
  const auto& route = rig.planner.route();
  REQUIRE(route.size() == 9);
  CHECK(rig.planner.clockwise_points() == 5);
  check_point(route[1], 4, 4);
  check_point(route[3], 2, -0.5);
  check_point(route[8], 0, 0);
}

TEST_CASE("GGS: degenerate inputs") {
  GgsRig rig;
  REQUIRE(rig.costmap.build(rig.grid) == algos::Costmap::BuildResult::built);
  std::uint64_t work = 0;
  FixedVector<SnapshotKeyframe> none(4);
  CHECK(rig.planner.plan(rig.costmap, none, {0, 0}, work) == GgsOutcome::no_keyframes);
  CHECK(rig.planner.route().empty());
  FixedVector<SnapshotKeyframe> two(4);
  two.push_back(kf(0, 0, 0));
  two.push_back(kf(1, 3, 0));
  REQUIRE(rig.planner.plan(rig.costmap, two, {2.9, 0}, work) == GgsOutcome::planned);
  REQUIRE(rig.planner.route().size() == 3);  // k0 k1 k0
  check_point(rig.planner.route()[0], 3, 0);
  check_point(rig.planner.route()[1], 0, 0);
  check_point(rig.planner.route()[2], 3, 0);
  CHECK(rig.planner.plan(rig.costmap, two, {50, 50}, work) == GgsOutcome::robot_outside);
}

TEST_CASE("SAE options: defaults valid, bad values named") {
  SaeOptions o;
  CHECK(o.validate());
  CHECK(o.home_rotation_rad() == Approx(4.0 * kPi));
  o.alc.gamma = 0.5;
  o.alc.T0_s = -1.0;
  o.alc.uncertainty_threshold_m2 = std::numeric_limits<double>::quiet_NaN();
  const Status s = o.validate();
  REQUIRE_FALSE(s);
  CHECK(s.message().find("gamma") != std::string::npos);
  CHECK(s.message().find("T0_s") != std::string::npos);
  CHECK(s.message().find("uncertainty_threshold_m2") != std::string::npos);
}

TEST_CASE(
    "reachable cells: the flood's ring queue holds the wavefront; a fuller one is queue_full") {
  algos::CostmapOptions bare;
  bare.footprint_radius_m = 0.01;
  bare.inflation_margin_m = 0.0;
  bare.gradient_distance_m = 0.0;
  // A serpentine corridor: free rows y = 0, 2, ..., 20, walls between them open at x = 20 and
  // x = 0 in turn. Every cell has one unvisited neighbour when it is expanded (diagonals cut
  // no corners), so a ring of one entry floods all 11 x 21 + 10 = 241 free cells, wrapping at
  // every step.
  algos::OccupancyGrid snake = test::unknown_grid(21, 21);
  for (int y = 0; y < 21; ++y)
    for (int x = 0; x < 21; ++x) {
      const bool opening = (y % 4 == 1 && x == 20) || (y % 4 == 3 && x == 0);
      snake.set_log_odds({x, y}, y % 2 == 0 || opening ? -2.0f : 2.0f);
    }
  algos::Costmap snake_costmap;
  REQUIRE(test::build_costmap(snake_costmap, snake, bare));
  ReachableCells reach;
  REQUIRE(reach.reserve(snake_costmap.cell_count(), 1));
  std::uint64_t work = 0;
  REQUIRE(reach.flood(snake_costmap, {0, 0}, work) == ReachableCells::FloodResult::flooded);
  CHECK(reach.reachable_count() == 241);
  CHECK(reach.reachable({0, 20}));
  CHECK(reach.reachable({20, 1}));
  CHECK_FALSE(reach.reachable({5, 1}));
  // A corridor flooded from its middle: the start's expansion queues both neighbours, one more
  // than a ring of one holds. Nothing reads as reachable then; a ring of two floods all 9.
  algos::OccupancyGrid corridor = test::unknown_grid(9, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 9; ++x) corridor.set_log_odds({x, y}, y == 1 ? -2.0f : 2.0f);
  algos::Costmap corridor_costmap;
  REQUIRE(test::build_costmap(corridor_costmap, corridor, bare));
  REQUIRE(reach.reserve(corridor_costmap.cell_count(), 1));
  CHECK(reach.flood(corridor_costmap, {4, 1}, work) == ReachableCells::FloodResult::queue_full);
  CHECK_FALSE(reach.reachable({4, 1}));
  CHECK(reach.reachable_count() == 0);
  REQUIRE(reach.reserve(corridor_costmap.cell_count(), 2));
  CHECK(reach.flood(corridor_costmap, {4, 1}, work) == ReachableCells::FloodResult::flooded);
  CHECK(reach.reachable_count() == 9);
  CHECK(ReachableCells::bytes_required(640000) == 640000 / 8 + 32768 * 4);
  CHECK_FALSE(reach.reserve(10, 0));
}
