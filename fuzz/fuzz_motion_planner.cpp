// Fuzzes the motion planner on random small grids, poses, plans and scans for up to 40 ticks,
// driving an exact unicycle with its commands. Byte layout: grid width and height (cells of
// 5 cm), robot pose, base limits, then per plan its kind, waypoints and yaw; per tick a byte of
// events (new plan, corrupted scan beams, corrupted measured velocity, a clock jump); the rest
// of the bytes are the grid's cells, 2 bits each (0 unknown, 1 free, 2 occupied, 3 free).
// Scans are ray-cast through the grid, then some beams replaced by arbitrary values (NaN,
// infinities, negative). abort() on any violated invariant:
//  - every command is finite; a tick with invalid input commands (0, 0);
//  - every command is within the planner's and the base's speed limits, and (except a counted
//    collision-guard stop) within the acceleration limits of the measured velocity (clamped into
//    the speed limits: from beyond them the speed limit wins);
//  - the base never drives into a lethal cell: its clearance from occupied cells never falls
//    below the smaller of the footprint radius and its clearance at the start (2 cm of slack
//    for the 5 cm local field), while the measured velocity is the one it executes;
//  - the work units of a tick are bounded by the local field and the rollouts it may make.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/mapping/scan.hpp"
#include "algos/motion/motion_planner.hpp"
#include "fuzz/fuzz_grid.hpp"
#include "fuzz/fuzz_input.hpp"
#include "tests/test_motion_support.hpp"

using namespace sae;
using namespace sae::algos;
using sae::fuzz::require;

namespace {

// Distance from p to the nearest occupied cell (as a square); +inf when none.
double clearance(const OccupancyGrid& grid, Point2 p) {
  double best = 1e9;
  const double half = 0.5 * grid.resolution_m();
  for (int y = 0; y < grid.height(); ++y)
    for (int x = 0; x < grid.width(); ++x) {
      if (grid.state({x, y}) != CellState::occupied) continue;
      const Point2 c = grid.center_of({x, y});
      const double dx = std::max(0.0, std::fabs(p.x - c.x) - half);
      const double dy = std::max(0.0, std::fabs(p.y - c.y) - half);
      best = std::min(best, std::hypot(dx, dy));
    }
  return best;
}

void cast_scan(const OccupancyGrid& grid, const ScanGeometry& geometry, const Pose2& pose,
               std::vector<float>& ranges) {
  const Pose2 sensor = pose.compose(geometry.mount());
  const double max_r = geometry.options().max_range_m, min_r = geometry.options().min_range_m;
  for (std::size_t b = 0; b < geometry.beam_count(); ++b) {
    const double angle = sensor.yaw + geometry.bearing_rad(b);
    const Point2 d{std::cos(angle), std::sin(angle)};
    double hit = 1e9;
    for (double t = 0.0; t < max_r; t += 0.02) {
      const CellIndex c = grid.cell_at({sensor.x + t * d.x, sensor.y + t * d.y});
      if (grid.contains(c) && grid.state(c) == CellState::occupied) {
        hit = t;
        break;
      }
    }
    ranges[b] = (hit >= min_r && hit <= max_r) ? static_cast<float>(hit) : 0.0f;
  }
}

Plan read_plan(fuzz::FuzzInput& in, const OccupancyGrid& grid, std::uint32_t id) {
  Plan plan;
  plan.reserve(64);
  plan.plan_id = id;
  const std::uint8_t kind = in.u8();
  plan.kind = static_cast<PlanKind>(kind % 4);
  const double w = grid.width() * grid.resolution_m(), h = grid.height() * grid.resolution_m();
  if (plan.kind == PlanKind::follow_path) {
    const int n = in.between(0, 12);
    for (int i = 0; i < n; ++i)
      plan.path.push_back({in.real_or_raw(-0.5, w + 0.5), in.real_or_raw(-0.5, h + 0.5)});
  }
  if ((kind & 0x10u) != 0 || plan.kind == PlanKind::rotate_to_yaw)
    plan.final_yaw_rad = in.real_or_raw(-4.0, 4.0);
  plan.rotation_rad = in.real_or_raw(-13.0, 13.0);
  if ((kind & 0x20u) != 0) plan.position_tolerance_m = in.real_or_raw(-0.1, 0.5);
  if ((kind & 0x40u) != 0) plan.timeout_s = in.real_or_raw(0.0, 10.0);
  return plan;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 16) return 0;
  fuzz::FuzzInput in(data, size);
  const int w = 8 + in.u8() % 41, h = 8 + in.u8() % 41;
  OccupancyGrid grid = fuzz::unknown_grid(w, h);
  Pose2 pose{in.real(0.0, w * 0.05), in.real(0.0, h * 0.05), in.real(-kPi, kPi)};
  hal::BaseLimits limits;
  limits.max_linear_m_s = in.real(0.05, 0.6);
  limits.max_angular_rad_s = in.real(0.2, 2.0);
  limits.max_linear_accel_m_s2 = in.real(0.1, 1.0);
  limits.max_angular_accel_rad_s2 = in.real(0.3, 3.0);
  limits.wheel_base_m = 0.23;
  limits.footprint_radius_m = in.real(0.0, 0.25);
  const std::uint8_t ticks = in.u8();
  // The cells come from the end of the input, so that the plan and tick bytes in front of them
  // can grow without shifting the map.
  const std::size_t cell_bytes = static_cast<std::size_t>((w * h + 3) / 4);
  const std::size_t usable = in.remaining() > cell_bytes ? in.remaining() - cell_bytes : 0;
  fuzz::fill_grid_from_bits(grid, in.rest() + usable, in.remaining() - usable, 1u);
  fuzz::FuzzInput events(in.rest(), usable);

  // 64 beams over 60 degrees (tests/test_motion_support.hpp's sensor, narrower).
  static const ScanGeometry geometry = [] {
    ScanGeometry g;
    require(test::configure_test_geometry(64, 8, g));
    return g;
  }();
  MotionOptions mo;
  mo.path_capacity = 64;
  mo.max_scan_beams = 64;
  // A 2 m local field (41 x 41 cells) instead of 4 m: the grids are at most 2.4 m wide, and a
  // tick costs a quarter as much under the sanitizers.
  mo.local_window_m = 2.0;
  static MotionPlanner planner;
  require(static_cast<bool>(planner.reserve(mo)));
  std::vector<float> ranges(geometry.beam_count(), 0.0f);

  const double radius =
      limits.footprint_radius_m > 0.0 ? limits.footprint_radius_m : mo.footprint_radius_m;
  const double floor_m = std::min(radius, clearance(grid, pose.position())) - 0.02;
  planner.set_plan(read_plan(events, grid, 1));
  hal::VelocityCommand measured;
  // A measured velocity made up by the input may claim the base is already reversing fast; the
  // acceleration limits then keep it reversing for a while, so the lethal-cell check holds only
  // while the measured velocity is the executed one.
  bool honest = true;
  hal::TimeNs now_ns = 1'000'000'000;
  hal::TimeNs last_ns = -1;
  // Work bound: the local field's cells (twice: obstacles and unobserved space) plus every
  // candidate's rollout steps, with room for the path and carrot searches.
  const double field_cells = std::pow(mo.local_window_m / mo.local_resolution_m + 1.0, 2.0);
  const double rollouts = static_cast<double>(mo.linear_samples) * mo.angular_samples *
                          (mo.horizon_s / mo.sim_step_s + 1.0);
  const double max_work = 4.0 * field_cells + 4.0 * rollouts * (1.0 + ranges.size()) + 1e5;
  for (int tick = 0; tick < 1 + ticks % 40; ++tick) {
    const std::uint8_t e = events.u8();
    if ((e & 0x07u) == 0x07u) planner.set_plan(read_plan(events, grid, 2 + tick));
    cast_scan(grid, geometry, pose, ranges);
    if ((e & 0x08u) != 0)
      for (int k = events.u8() % 8; k > 0; --k)
        ranges[events.u8() % ranges.size()] = static_cast<float>(events.raw_double());
    hal::VelocityCommand reported = measured;
    if ((e & 0x30u) == 0x30u) {
      reported = {events.real_or_raw(-1.0, 1.0), events.real_or_raw(-3.0, 3.0)};
      honest = false;
    }
    if ((e & 0xc0u) == 0xc0u) now_ns += hal::from_seconds(events.real(0.0, 5.0));

    const MotionInput input =
        test::motion_input(now_ns, pose, reported, limits, ranges.data(), geometry, &grid);
    const MotionStatus before = planner.status();
    const hal::VelocityCommand cmd = planner.update(input);
    const MotionStatus& after = planner.status();
    require(std::isfinite(cmd.linear_m_s) && std::isfinite(cmd.angular_rad_s));
    require(after.work_units - before.work_units <= static_cast<std::uint64_t>(max_work));
    if (after.invalid_input_ticks != before.invalid_input_ticks) {
      require(cmd.linear_m_s == 0.0 && cmd.angular_rad_s == 0.0);
    } else {
      const double vmax = std::min(mo.max_linear_m_s, limits.max_linear_m_s);
      const double wmax = std::min(mo.max_angular_rad_s, limits.max_angular_rad_s);
      require(std::fabs(cmd.linear_m_s) <= vmax + 1e-9);
      require(std::fabs(cmd.angular_rad_s) <= wmax + 1e-9);
      const double dt = last_ns < 0
                            ? mo.control_period_s
                            : std::min(hal::to_seconds(now_ns - last_ns), mo.control_period_s);
      // From a measured velocity beyond the speed limits the limits win: the ramp starts at the
      // measured velocity clamped into them.
      const double v0 = std::max(-vmax, std::min(vmax, reported.linear_m_s));
      const double w0 = std::max(-wmax, std::min(wmax, reported.angular_rad_s));
      if (after.emergency_stops == before.emergency_stops) {
        require(std::fabs(cmd.linear_m_s - v0) <= limits.max_linear_accel_m_s2 * dt + 1e-9);
        require(std::fabs(cmd.angular_rad_s - w0) <= limits.max_angular_accel_rad_s2 * dt + 1e-9);
      }
      last_ns = now_ns;
    }
    // Exact unicycle integration of the command over one control period.
    const double dt_s = mo.control_period_s;
    pose = test::unicycle_step(pose, cmd.linear_m_s, cmd.angular_rad_s, dt_s);
    measured = cmd;
    now_ns += hal::from_seconds(dt_s);
    if (honest) require(clearance(grid, pose.position()) >= floor_m);
  }
  return 0;
}
