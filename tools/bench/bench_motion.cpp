// Motion planner cost per control tick: update() with a 160-beam live scan and a 20 m x 14 m
// (280 m^2) snapshot grid at 0.05 m, following a 25 m path through a door and past clutter, and
// spinning a full turn. Heap allocations inside set_plan() and update() are counted (must be 0).

#include <cmath>
#include <cstdio>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/mapping/scan.hpp"
#include "algos/motion/motion_planner.hpp"
#include "engine/allocation_counter.hpp"
#include "hal/support/random.hpp"
#include "tests/test_motion_support.hpp"
#include "tools/bench/support.hpp"
#include "tools/common/process_memory.hpp"

namespace {

using namespace sae;
using namespace sae::algos;

void fill_box(OccupancyGrid& grid, double x0, double y0, double x1, double y1) {
  const CellIndex a = grid.cell_at({x0, y0}), b = grid.cell_at({x1, y1});
  for (int y = std::max(a.y, 0); y <= std::min(b.y, grid.height() - 1); ++y)
    for (int x = std::max(a.x, 0); x <= std::min(b.x, grid.width() - 1); ++x)
      grid.set_log_odds({x, y}, 3.0f);
}

void add_segment(std::vector<Point2>& path, Point2 a, Point2 b) {
  const int n = static_cast<int>(std::ceil(distance(a, b) / 0.05));
  for (int i = path.empty() ? 0 : 1; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    path.push_back({a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)});
  }
}

struct Bench {
  OccupancyGrid grid;
  ScanGeometry geometry;
  std::vector<float> ranges = std::vector<float>(160, 0.0f);
  Pose2 pose;
  hal::VelocityCommand velocity;
  hal::BaseLimits limits;
  hal::TimeNs now_ns = 0;

  void cast_scan() {
    const Pose2 sensor = pose.compose(geometry.mount());
    for (std::size_t b = 0; b < geometry.beam_count(); ++b) {
      const double angle = sensor.yaw + geometry.bearing_rad(b);
      const double dx = std::cos(angle), dy = std::sin(angle);
      float range = 0.0f;
      for (double t = geometry.options().min_range_m; t < geometry.options().max_range_m;
           t += 0.02) {
        const CellIndex c = grid.cell_at({sensor.x + t * dx, sensor.y + t * dy});
        if (!grid.contains(c)) break;
        if (grid.state(c) == CellState::occupied) {
          range = static_cast<float>(t);
          break;
        }
      }
      ranges[b] = range;
    }
  }

  // Runs the plan to its end; appends update() times (ms) and returns the heap allocations
  // counted inside update().
  std::uint64_t run(MotionPlanner& planner, std::vector<double>& samples_ms,
                    std::vector<double>& cpu_ms, int max_ticks) {
    std::uint64_t allocations = 0;
    for (int tick = 0; tick < max_ticks; ++tick) {
      if (planner.status().outcome != MotionOutcome::active) break;
      cast_scan();
      const MotionInput in =
          test::motion_input(now_ns, pose, velocity, limits, ranges.data(), geometry, &grid);
      const engine::AllocationScope scope;
      const double start = bench::host_time_ms();
      const double cpu_start = bench::thread_cpu_time_ms();
      const hal::VelocityCommand cmd = planner.update(in);
      cpu_ms.push_back(bench::thread_cpu_time_ms() - cpu_start);
      samples_ms.push_back(bench::host_time_ms() - start);
      allocations += scope.allocations();
      const double dt = 0.1;
      pose = test::unicycle_step(pose, cmd.linear_m_s, cmd.angular_rad_s, dt);
      velocity = cmd;
      now_ns += hal::from_seconds(dt);
    }
    return allocations;
  }
};

}  // namespace

int main() {
  Bench bench;
  OccupancyOptions grid_options;
  grid_options.resolution_m = 0.05;
  if (!bench.grid.reserve(grid_options, 400, 280, Point2{0.0, 0.0})) return 1;
  for (std::size_t i = 0; i < bench.grid.cell_count(); ++i) bench.grid.add_log_odds(i, -2.0f);
  // Outer walls, an interior wall at x = 10 with a 1 m door at y in [6.5, 7.5], and 120 random
  // clutter boxes kept 0.8 m away from the path.
  fill_box(bench.grid, 0.0, 0.0, 20.0, 0.1);
  fill_box(bench.grid, 0.0, 13.9, 20.0, 14.0);
  fill_box(bench.grid, 0.0, 0.0, 0.1, 14.0);
  fill_box(bench.grid, 19.9, 0.0, 20.0, 14.0);
  fill_box(bench.grid, 10.0, 0.0, 10.1, 6.5);
  fill_box(bench.grid, 10.0, 7.5, 10.1, 14.0);
  std::vector<Point2> points;
  add_segment(points, {1.0, 7.0}, {18.0, 7.0});
  add_segment(points, {18.0, 7.0}, {18.0, 12.0});
  add_segment(points, {18.0, 12.0}, {15.0, 12.0});
  Random random(11);
  for (int placed = 0; placed < 120;) {
    const double x = random.uniform(0.5, 19.5), y = random.uniform(0.5, 13.5);
    double nearest = 1e9;
    for (const Point2& p : points) nearest = std::min(nearest, distance(p, {x, y}));
    if (nearest < 0.8 + 0.2) continue;
    fill_box(bench.grid, x - 0.1, y - 0.1, x + 0.1, y + 0.1);
    ++placed;
  }

  hal::DepthSensorInfo sensor;
  sensor.intrinsics = {160, 120, 80.0 / std::tan(30.0 * kPi / 180.0), 138.6, 80.0, 60.0};
  sensor.min_range_m = 0.1;
  sensor.max_range_m = 4.0;
  sensor.mount = Pose2{0.1, 0.0, 0.0};
  ScanOptions scan_options;
  if (!bench.geometry.configure(sensor, scan_options)) return 1;
  bench.limits = test::test_limits();

  MotionOptions options;
  MotionPlanner planner;
  if (!planner.reserve(options)) return 1;
  std::printf("grid %d x %d cells (%.0f m^2), %zu beams, planner bytes_required %zu\n",
              bench.grid.width(), bench.grid.height(),
              bench.grid.width() * bench.grid.height() * 0.0025, bench.geometry.beam_count(),
              MotionPlanner::bytes_required(options));

  Plan plan;
  plan.reserve(options.path_capacity);
  plan.kind = PlanKind::follow_path;
  for (const Point2& p : points) plan.path.push_back(p);
  plan.final_yaw_rad = kPi;
  plan.plan_id = 1;

  std::vector<double> follow_ms, spin_ms, follow_cpu_ms, spin_cpu_ms;
  follow_cpu_ms.reserve(4000);
  spin_cpu_ms.reserve(400);
  follow_ms.reserve(4000);
  spin_ms.reserve(400);
  bench.pose = {1.0, 7.0, 0.0};
  std::uint64_t set_plan_allocations = 0;
  {
    const engine::AllocationScope scope;
    planner.set_plan(plan);  // a 1k-waypoint plan copied into the reserved buffers
    set_plan_allocations = scope.allocations();
  }
  const std::uint64_t follow_allocations = bench.run(planner, follow_ms, follow_cpu_ms, 3000);
  std::printf("follow_path: outcome %s after %zu ticks at (%.2f, %.2f)\n",
              to_string(planner.status().outcome), follow_ms.size(), bench.pose.x, bench.pose.y);

  Plan spin;
  spin.kind = PlanKind::rotate_full_turn;
  spin.rotation_rad = 2.0 * kPi;
  spin.plan_id = 2;
  planner.set_plan(spin);
  const std::uint64_t spin_allocations = bench.run(planner, spin_ms, spin_cpu_ms, 1000);
  std::printf("rotate_full_turn: outcome %s after %zu ticks\n", to_string(planner.status().outcome),
              spin_ms.size());

  bench::print_row("motion update follow_path (160 beams, 280 m2)", bench::summarize(follow_ms),
                   "ms");
  bench::print_row("motion update rotate_full_turn", bench::summarize(spin_ms), "ms");
  bench::print_row("motion update follow_path, thread CPU", bench::summarize(follow_cpu_ms), "ms");
  bench::print_row("motion update rotate_full_turn, thread CPU", bench::summarize(spin_cpu_ms),
                   "ms");
  std::printf(
      "allocations: set_plan %llu, update() follow_path %llu, rotate_full_turn %llu (counting "
      "%s)\n",
      static_cast<unsigned long long>(set_plan_allocations),
      static_cast<unsigned long long>(follow_allocations),
      static_cast<unsigned long long>(spin_allocations),
      engine::allocation_counting_enabled() ? "on" : "off");
  std::printf("peak memory %.1f MiB\n",
              static_cast<double>(tools::peak_memory_bytes()) / (1024.0 * 1024.0));
  return 0;
}
