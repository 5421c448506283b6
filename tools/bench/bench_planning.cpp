// Frontier exploration planning on a 280 m2 home at 5 cm (20 m x 14 m, six rooms with doors and
// furniture, generated here): costmap build, full frontier detection + viewpoints, incremental
// detection after one narrow-FoV scan, A* across the home, Dijkstra-field frontier selection.
// Prints median/p99/max (host time, ms), allocations inside the timed calls and peak memory.
#include <time.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/astar.hpp"
#include "algos/planning/blacklist.hpp"
#include "algos/planning/costmap.hpp"
#include "algos/planning/frontier_cost.hpp"
#include "algos/planning/frontier_detector.hpp"
#include "algos/planning/viewpoint.hpp"
#include "engine/allocation_counter.hpp"
#include "hal/support/pose2.hpp"
#include "tests/test_planning_grids.hpp"
#include "tools/bench/support.hpp"
#include "tools/common/process_memory.hpp"

using namespace sae;
using namespace sae::algos;

namespace {
constexpr int kWidth = 400, kHeight = 280;  // 20 m x 14 m

// Cells x0..x1, y0..y1 (inclusive).
struct Box {
  int x0, y0, x1, y1;
};

struct Home {
  std::vector<char> occupied = std::vector<char>(static_cast<std::size_t>(kWidth * kHeight), 0);
  void box(const Box& b, char v) {
    for (int y = b.y0; y <= b.y1; ++y)
      for (int x = b.x0; x <= b.x1; ++x) occupied[static_cast<std::size_t>(y * kWidth + x)] = v;
  }
  Home() {
    // The outer walls, then the inner ones at x = 6.5 m, x = 13.25 m and y = 7 m.
    const Box walls[] = {{0, 0, kWidth - 1, 2},      {0, kHeight - 3, kWidth - 1, kHeight - 1},
                         {0, 0, 2, kHeight - 1},     {kWidth - 3, 0, kWidth - 1, kHeight - 1},
                         {130, 0, 132, kHeight - 1}, {265, 0, 267, kHeight - 1},
                         {0, 139, kWidth - 1, 141}};
    // Doors (0.9 m) through the inner walls.
    const Box doors[] = {{130, 60, 132, 77},   {130, 200, 132, 217}, {265, 90, 267, 107},
                         {265, 180, 267, 197}, {50, 139, 67, 141},   {190, 139, 207, 141},
                         {320, 139, 337, 141}};
    const Box furniture[] = {{40, 30, 80, 50},   {160, 170, 230, 185}, {300, 40, 310, 100},
                             {20, 220, 35, 260}, {330, 230, 380, 250}, {200, 60, 215, 75}};
    for (const Box& b : walls) box(b, 1);
    for (const Box& b : doors) box(b, 0);
    for (const Box& b : furniture) box(b, 1);
  }
  bool at(CellIndex c) const {
    return c.x < 0 || c.y < 0 || c.x >= kWidth || c.y >= kHeight ||
           occupied[static_cast<std::size_t>(c.y * kWidth + c.x)];
  }
};

// One 60-degree, 4 m, 60-beam depth scan of the home from `pose` into `map`.
CellBox scan(OccupancyGrid& map, const Home& home, const Pose2& pose) {
  return test::cast_beams(
      map, [&home](CellIndex c) { return home.at(c); }, pose, 60.0 * kPi / 180.0, 4.0, 60);
}

std::vector<Pose2> tour() {
  // Through the lower three rooms and into the upper ones, turning as it goes.
  const std::vector<Point2> waypoints = {{1.5, 1.5},   {3.0, 4.5},  {5.5, 3.4},   {8.0, 3.4},
                                         {11.0, 2.0},  {12.0, 5.0}, {14.5, 5.0},  {17.0, 3.0},
                                         {18.5, 6.0},  {16.4, 7.5}, {16.4, 10.0}, {14.0, 9.4},
                                         {10.0, 10.5}, {6.0, 10.4}, {3.0, 10.0},  {2.9, 6.0}};
  std::vector<Pose2> poses;
  for (std::size_t w = 1; w < waypoints.size(); ++w) {
    const Point2 a = waypoints[w - 1], b = waypoints[w];
    const double heading = std::atan2(b.y - a.y, b.x - a.x);
    const int steps = static_cast<int>(distance(a, b) / 0.2) + 1;
    for (int s = 0; s < steps; ++s) {
      const double t = static_cast<double>(s) / steps;
      poses.push_back({a.x + t * (b.x - a.x), a.y + t * (b.y - a.y),
                       heading + 0.5 * std::sin(0.3 * static_cast<double>(poses.size()))});
    }
  }
  return poses;
}

// This thread's CPU time (ms): the machine is shared, and descheduled time is not ours. Both this
// and host (wall) time are printed.
double cpu_time_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

void alloc_row(const char* name, std::uint64_t allocations) {
  std::printf("%-44s allocations inside timed calls: %llu\n", name,
              static_cast<unsigned long long>(allocations));
}
}  // namespace

bool g_use_cpu_time = true;
double now_ms() { return g_use_cpu_time ? cpu_time_ms() : bench::host_time_ms(); }

int main(int argc, char** argv) {
  // --wall: host (wall-clock) time instead of this thread's CPU time.
  g_use_cpu_time = !(argc > 1 && std::string(argv[1]) == "--wall");
  std::printf("timing: %s\n", g_use_cpu_time ? "thread CPU time (ms)" : "host wall time (ms)");
  const Home home;
  OccupancyOptions go;
  go.resolution_m = 0.05;
  OccupancyGrid map, truth;
  if (!map.reserve(go, kWidth, kHeight, Point2{0.0, 0.0}) ||
      !truth.reserve(go, kWidth, kHeight, Point2{0.0, 0.0}))
    return 1;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) truth.set_log_odds({x, y}, home.at({x, y}) ? 2.0f : -2.0f);

  FrontierOptions fo;
  fo.max_frontiers = 128;
  fo.max_frontier_cells = 32768;
  Costmap costmap;
  FrontierDetector full, incremental;
  ViewpointGenerator viewpoints;
  GridPlanner planner;
  FrontierSelector selector;
  Blacklist blacklist;
  if (!costmap.reserve(CostmapOptions{}, map) || !full.reserve(fo, kWidth, kHeight) ||
      !incremental.reserve(fo, kWidth, kHeight) ||
      !viewpoints.reserve(ViewpointOptions{}, fo.max_frontiers, 0.05) ||
      !planner.reserve(AstarOptions{}, map.cell_count()) ||
      !selector.reserve(FrontierCostOptions{}, fo.max_frontiers) ||
      !blacklist.reserve(BlacklistOptions{}))
    return 1;
  const std::size_t bytes =
      Costmap::bytes_required(CostmapOptions{}, kWidth, kHeight, 0.05) +
      2 * FrontierDetector::bytes_required(fo, kWidth, kHeight) +
      ViewpointGenerator::bytes_required(ViewpointOptions{}, fo.max_frontiers, 0.05) +
      GridPlanner::bytes_required(AstarOptions{}, map.cell_count()) +
      FrontierSelector::bytes_required(FrontierCostOptions{}, fo.max_frontiers);
  std::printf("home %d x %d cells at 5 cm (%.0f m2); planning bytes_required %zu\n", kWidth,
              kHeight, kWidth * kHeight * 0.0025, bytes);

  // Explore: every scan feeds the incremental detector (timed); every 10th pose runs the full pass.
  const std::vector<Pose2> poses = tour();
  std::vector<double> incremental_ms, full_ms, costmap_ms, select_ms, detect_only_ms;
  std::uint64_t inc_alloc = 0, full_alloc = 0, cost_alloc = 0, select_alloc = 0;
  std::size_t fallbacks = 0, frontier_sum = 0, valid_sum = 0, mismatches = 0;
  std::vector<double> outer_cells, candidates, field_expansions, inc_outer_cells;
  for (int k = 0; k < 8; ++k) scan(map, home, {1.5, 1.5, k * kPi / 4.0});
  incremental.detect(map, map.cell_at({1.5, 1.5}));
  PreviousGoal previous;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Pose2& pose = poses[i];
    const CellBox changed = scan(map, home, pose);
    const CellIndex robot = map.cell_at(pose.position());
    double elapsed = 0.0;
    {
      engine::AllocationScope scope;
      const double t0 = now_ms();
      incremental.update(map, robot, changed);
      elapsed = now_ms() - t0;
      inc_alloc += scope.allocations();
    }
    incremental_ms.push_back(elapsed);
    inc_outer_cells.push_back(
        static_cast<double>(incremental.stats().outer_cells + incremental.stats().inner_cells));
    if (incremental.stats().full_detection) ++fallbacks;
    if (i % 5 != 0) continue;
    {
      engine::AllocationScope scope;
      const double t0 = now_ms();
      costmap.build(map);
      elapsed = now_ms() - t0;
      cost_alloc += scope.allocations();
    }
    costmap_ms.push_back(elapsed);
    double t0 = 0.0, t1 = 0.0, t2 = 0.0;
    {
      engine::AllocationScope scope;
      t0 = now_ms();
      full.detect(map, robot);
      t1 = now_ms();
      valid_sum += viewpoints.generate(map, costmap, full);
      t2 = now_ms();
      full_alloc += scope.allocations();
    }
    detect_only_ms.push_back(t1 - t0);
    full_ms.push_back(t2 - t0);
    frontier_sum += full.frontier_count();
    outer_cells.push_back(static_cast<double>(full.stats().outer_cells));
    candidates.push_back(static_cast<double>(viewpoints.candidates_evaluated()));
    if (full.frontier_count() != incremental.frontier_count()) ++mismatches;
    {
      Selection sel;
      {
        engine::AllocationScope scope;
        const double ts = now_ms();
        sel = selector.select(costmap, planner, pose, viewpoints.viewpoints(), full, previous,
                              blacklist);
        elapsed = now_ms() - ts;
        select_alloc += scope.allocations();
      }
      select_ms.push_back(elapsed);
      field_expansions.push_back(static_cast<double>(planner.expansions()));
      if (sel.outcome == SelectionOutcome::selected) {
        const Viewpoint& v = viewpoints.viewpoints()[sel.viewpoint_index];
        previous.valid = true;
        previous.viewpoint = v.pose.position();
        previous.frontier_centroid = full.frontier(v.frontier_index).centroid;
      }
    }
  }
  std::printf(
      "tour: %zu scans, %zu incremental fallbacks to full, mean %.1f frontiers, %.1f valid "
      "viewpoints per full pass, %zu frontier-count mismatches full vs incremental\n",
      poses.size(), fallbacks, static_cast<double>(frontier_sum) / full_ms.size(),
      static_cast<double>(valid_sum) / full_ms.size(), mismatches);
  bench::print_row("costmap build (112k cells)", bench::summarize(costmap_ms), "ms");
  bench::print_row("full detection only", bench::summarize(detect_only_ms), "ms");
  bench::print_row("full detection + viewpoints", bench::summarize(full_ms), "ms");
  bench::print_row("incremental detection after one scan", bench::summarize(incremental_ms), "ms");
  bench::print_row("selection (Dijkstra field + costs)", bench::summarize(select_ms), "ms");
  bench::print_row("work: full detection outer BFS", bench::summarize(outer_cells), "cells");
  bench::print_row("work: incremental BFS (outer + inner)", bench::summarize(inc_outer_cells),
                   "cells");
  bench::print_row("work: viewpoint candidates per pass", bench::summarize(candidates), "poses");
  bench::print_row("work: selection Dijkstra", bench::summarize(field_expansions), "expansions");
  alloc_row("costmap build", cost_alloc);
  alloc_row("full detection + viewpoints", full_alloc);
  alloc_row("incremental detection", inc_alloc);
  alloc_row("selection", select_alloc);

  // A* across the fully known home: corner room to the opposite corner room and back.
  Costmap truth_costmap;
  if (!truth_costmap.reserve(CostmapOptions{}, truth) ||
      truth_costmap.build(truth) != Costmap::BuildResult::built)
    return 1;
  const std::vector<std::pair<Point2, Point2>> pairs = {
      {{1.0, 1.0}, {19.0, 13.0}}, {{19.0, 13.0}, {1.0, 1.0}}, {{0.6, 13.0}, {19.0, 1.0}},
      {{19.0, 1.0}, {0.6, 13.0}}, {{3.0, 3.5}, {17.5, 11.0}}, {{10.0, 1.0}, {10.0, 13.0}}};
  std::vector<double> astar_ms, astar_length_m;
  std::vector<double> expansions;
  std::uint64_t astar_alloc = 0;
  for (int repeat = 0; repeat < 20; ++repeat) {
    for (const auto& pr : pairs) {
      SearchStatus s;
      double elapsed = 0.0;
      {
        engine::AllocationScope scope;
        const double t0 = now_ms();
        planner.begin(truth_costmap, truth_costmap.cell_at(pr.first),
                      truth_costmap.cell_at(pr.second));
        while ((s = planner.step(100000)) == SearchStatus::running) {
        }
        elapsed = now_ms() - t0;
        astar_alloc += scope.allocations();
      }
      astar_ms.push_back(elapsed);
      if (s == SearchStatus::found && repeat == 0) {
        astar_length_m.push_back(planner.summarize_path(truth_costmap.cell_at(pr.second)).length_m);
        expansions.push_back(static_cast<double>(planner.expansions()));
      } else if (s != SearchStatus::found) {
        std::printf("A* %s\n", to_string(s));
      }
    }
  }
  bench::print_row("A* across the home (known map)", bench::summarize(astar_ms), "ms");
  bench::print_row("A* path length", bench::summarize(astar_length_m), "m");
  bench::print_row("A* expansions", bench::summarize(expansions), "cells");
  alloc_row("A*", astar_alloc);
  std::printf("peak memory %.1f MB\n", static_cast<double>(tools::peak_memory_bytes()) / 1e6);
  return 0;
}
