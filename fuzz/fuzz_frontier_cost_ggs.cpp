// Fuzzes the frontier selection (the cost L + beta A + zeta I of every viewpoint, with a
// blacklist) and the GGS planner's hull tour on small arbitrary grids. Byte layout: width,
// height, robot x, y, yaw, options, a previous goal, up to 8 blacklist entries, up to 24
// keyframe positions (any double now and then); the rest are the grid's cells, 2 bits each
// (0 unknown, 1 free, 2 occupied, 3 free). abort() on any violated invariant:
//  - blacklist: an invalid entry is refused and changes nothing, an added one contains its
//    position, a full list refuses; an unchanged grid expires nothing;
//  - selection: a selected viewpoint is valid, reachable, not lethal, not blacklisted, costs
//    exactly L + beta A + zeta I and no more than any other selectable one; a candidate is
//    blacklisted exactly when its viewpoint or frontier centroid is; the selection made in
//    slices of a few expansions equals the one made in one go;
//  - GGS: a planned route is non-empty, tours its kept vertices (1, 3 or 2n + 1 points, ending
//    where it starts), each kept goal is a reachable non-lethal cell touching the snap disc of
//    its hull vertex, and kept goals are at least the skip distance apart; the sliced plan
//    equals the whole one.
#include <cmath>
#include <cstdint>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/astar.hpp"
#include "algos/planning/blacklist.hpp"
#include "algos/planning/costmap.hpp"
#include "algos/planning/frontier_cost.hpp"
#include "algos/planning/frontier_detector.hpp"
#include "algos/planning/viewpoint.hpp"
#include "fsm/planners/ggs_planner.hpp"
#include "fuzz/fuzz_grid.hpp"
#include "fuzz/fuzz_input.hpp"

using namespace sae;
using namespace sae::algos;
using sae::fuzz::require;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 12) return 0;
  fuzz::FuzzInput in(data, size);
  const int w = 4 + in.u8() % 45, h = 4 + in.u8() % 45;
  OccupancyGrid grid = fuzz::unknown_grid(w, h);
  const double wm = w * 0.05, hm = h * 0.05;
  const Pose2 robot{in.real(0.0, wm), in.real(0.0, hm), in.real(-kPi, kPi)};
  const std::uint8_t opts = in.u8();
  PreviousGoal previous;
  previous.valid = (opts & 1u) != 0;
  previous.viewpoint = {in.real(0.0, wm), in.real(0.0, hm)};
  previous.frontier_centroid = {in.real(0.0, wm), in.real(0.0, hm)};
  struct Entry {
    Point2 p;
    double r, t;
  };
  std::vector<Entry> entries(in.u8() % 9);
  for (Entry& e : entries)
    e = {{in.real_or_raw(0.0, wm), in.real_or_raw(0.0, hm)},
         in.real_or_raw(-0.1, 1.0),
         in.real_or_raw(0.0, 100.0)};
  std::vector<Point2> keyframe_points(in.u8() % 25);
  for (Point2& p : keyframe_points)
    p = {in.real_or_raw(-0.5, wm + 0.5), in.real_or_raw(-0.5, hm + 0.5)};
  const std::size_t slice = 1 + in.u8() % 64;
  fuzz::fill_grid_from_bits(grid, in.rest(), in.remaining(), 1u);

  // Blacklist.
  BlacklistOptions bo;
  bo.max_entries = 1 + (opts >> 1) % 6;
  Blacklist blacklist;
  require(static_cast<bool>(blacklist.reserve(bo)));
  for (const Entry& e : entries) {
    const std::size_t before = blacklist.size();
    const BlacklistAddResult r = blacklist.add(grid, e.p, e.r, e.t);
    const bool valid = std::isfinite(e.p.x) && std::isfinite(e.p.y) && std::isfinite(e.t) &&
                       e.r > 0.0 && e.r <= 10.0;
    if (!valid) {
      require(r == BlacklistAddResult::invalid && blacklist.size() == before);
    } else if (before == bo.max_entries) {
      require(r == BlacklistAddResult::full && blacklist.size() == before);
    } else {
      require(r == BlacklistAddResult::added && blacklist.size() == before + 1);
      require(blacklist.contains(e.p));
    }
  }
  require(blacklist.expire(grid, 1e9) == 0);

  // Frontiers, viewpoints, the selection.
  const CellIndex robot_cell = grid.cell_at(robot.position());
  FrontierOptions fo;
  fo.max_frontiers = 32;
  FrontierDetector detector;
  require(static_cast<bool>(detector.reserve(fo, w, h)));
  detector.detect(grid, robot_cell);
  Costmap costmap;
  CostmapOptions co;
  co.footprint_radius_m = 0.05 + 0.05 * ((opts >> 4) & 3u);
  require(static_cast<bool>(costmap.reserve(co, grid)));
  require(costmap.build(grid) == Costmap::BuildResult::built);
  ViewpointOptions vo;
  vo.max_candidates_total = 2000;
  ViewpointGenerator generator;
  require(static_cast<bool>(generator.reserve(vo, fo.max_frontiers, 0.05)));
  generator.generate(grid, costmap, detector);
  FrontierCostOptions fco;
  fco.max_expansions = 1 + static_cast<std::size_t>(data[size - 1]) * 40;
  FrontierSelector whole, sliced;
  require(static_cast<bool>(whole.reserve(fco, fo.max_frontiers)));
  require(static_cast<bool>(sliced.reserve(fco, fo.max_frontiers)));
  AstarOptions ao;
  GridPlanner planner_whole, planner_sliced;
  require(static_cast<bool>(planner_whole.reserve(ao, grid.cell_count())));
  require(static_cast<bool>(planner_sliced.reserve(ao, grid.cell_count())));
  const auto& viewpoints = generator.viewpoints();
  const Selection selection =
      whole.select(costmap, planner_whole, robot, viewpoints, detector, previous, blacklist);
  for (std::size_t i = 0; i < whole.costs().size(); ++i) {
    const CandidateCost& c = whole.costs()[i];
    require(c.viewpoint_index < viewpoints.size());
    const Viewpoint& v = viewpoints[c.viewpoint_index];
    const bool listed = blacklist.contains(v.pose.position()) ||
                        blacklist.contains(detector.frontier(v.frontier_index).centroid);
    if (v.status == ViewpointStatus::valid)
      require((c.outcome == CandidateOutcome::blacklisted) == listed);
    if (c.outcome != CandidateOutcome::selectable) continue;
    require(v.status == ViewpointStatus::valid && !listed);
    require(std::isfinite(c.cost_m) && std::isfinite(c.path_length_m) && c.path_length_m >= 0.0);
    require(c.cost_m == whole.cost_m(c.path_length_m, c.turn_rad, c.switch_indicator));
    require(c.path_length_m + 0.1 >= distance(robot.position(), v.pose.position()));
  }
  if (selection.outcome == SelectionOutcome::selected) {
    require(selection.viewpoint_index < viewpoints.size());
    const Viewpoint& v = viewpoints[selection.viewpoint_index];
    require(v.status == ViewpointStatus::valid && !costmap.lethal(v.cell));
    require(!blacklist.contains(v.pose.position()));
    for (std::size_t i = 0; i < whole.costs().size(); ++i)
      if (whole.costs()[i].outcome == CandidateOutcome::selectable)
        require(selection.cost_m <= whole.costs()[i].cost_m);
  }
  sliced.begin(costmap, planner_sliced, robot, viewpoints, detector, previous, blacklist);
  for (int guard = 0; !sliced.step(slice); ++guard) require(guard < 1000000);
  require(sliced.result().outcome == selection.outcome);
  if (selection.outcome == SelectionOutcome::selected) {
    require(sliced.result().viewpoint_index == selection.viewpoint_index);
    require(sliced.result().cost_m == selection.cost_m);
  }

  // GGS and its hull tour.
  FixedVector<fsm::SnapshotKeyframe> keyframes;
  keyframes.reserve_capacity(keyframe_points.size());
  for (std::size_t i = 0; i < keyframe_points.size(); ++i) {
    fsm::SnapshotKeyframe k;
    k.id = static_cast<std::uint32_t>(i);
    k.pose = {keyframe_points[i].x, keyframe_points[i].y, 0.0};
    keyframes.push_back(k);
  }
  fsm::GgsOptions ggs_options;
  ggs_options.max_points = 32;
  ggs_options.snap_radius_m = 0.05 * (1 + (opts >> 2) % 16);
  ggs_options.vertex_skip_distance_m = 0.1 * ((opts >> 3) % 8);
  fsm::GgsPlanner ggs, ggs_sliced;
  require(static_cast<bool>(ggs.reserve(ggs_options, grid.cell_count())));
  require(static_cast<bool>(ggs_sliced.reserve(ggs_options, grid.cell_count())));
  std::uint64_t work = 0, work_sliced = 0;
  const fsm::GgsOutcome outcome = ggs.plan(costmap, keyframes, robot.position(), work);
  fsm::GgsOutcome sliced_outcome =
      ggs_sliced.begin(costmap, keyframes, robot.position(), work_sliced);
  for (int guard = 0; sliced_outcome == fsm::GgsOutcome::running; ++guard) {
    require(guard < 1000000);
    sliced_outcome = ggs_sliced.step(slice, work_sliced);
  }
  require(sliced_outcome == outcome);
  require(ggs_sliced.route().size() == ggs.route().size());
  for (std::size_t i = 0; i < ggs.route().size(); ++i)
    require(ggs.route()[i].x == ggs_sliced.route()[i].x &&
            ggs.route()[i].y == ggs_sliced.route()[i].y);
  if (outcome != fsm::GgsOutcome::planned) return 0;
  const auto& route = ggs.route();
  const std::size_t n = ggs.kept().size();
  require(n >= 1);
  require(route.size() == (n == 1 ? 1 : n == 2 ? 3 : 2 * n + 1));
  require(route[0].x == route[route.size() - 1].x && route[0].y == route[route.size() - 1].y);
  for (std::size_t a = 0; a < n; ++a) {
    const fsm::GgsVertex& v = ggs.vertices()[ggs.kept()[a]];
    require(v.status == fsm::GgsVertexStatus::kept);
    const CellIndex c = grid.cell_at(v.goal);
    require(costmap.contains(c) && !costmap.lethal(c) && ggs.reachable().reachable(c));
    // A cell counts when it touches the snap disc: its centre within radius + half a diagonal.
    require(distance(v.goal, v.hull_point) <=
            ggs_options.snap_radius_m + 0.5 * 0.05 * std::sqrt(2.0) + 1e-9);
    for (std::size_t b = 0; b < a; ++b)
      require(distance(v.goal, ggs.vertices()[ggs.kept()[b]].goal) >=
              ggs_options.vertex_skip_distance_m);
  }
  return 0;
}
