#pragma once
// Test harness for the motion planner: a unicycle integrated exactly from the commands, a
// hand-built grid, live obstacles as line segments, and a ray-cast 160-beam scan. Every tick it
// checks the command against the speed and acceleration limits and records the smallest
// clearance between the base centre and any obstacle (occupied cell square or live segment).
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/mapping/scan.hpp"
#include "algos/motion/motion_planner.hpp"

namespace sae::test {

struct Segment {
  Point2 a, b;
};

inline double point_segment_distance(Point2 p, Point2 a, Point2 b) {
  const double ex = b.x - a.x, ey = b.y - a.y;
  const double l2 = ex * ex + ey * ey;
  double t = l2 > 0 ? ((p.x - a.x) * ex + (p.y - a.y) * ey) / l2 : 0.0;
  t = std::min(1.0, std::max(0.0, t));
  return std::hypot(p.x - (a.x + t * ex), p.y - (a.y + t * ey));
}

// Ray (origin o, unit direction d) against a segment; distance along the ray or +inf.
inline double ray_segment(Point2 o, Point2 d, const Segment& s) {
  const double ex = s.b.x - s.a.x, ey = s.b.y - s.a.y;
  const double denom = d.x * ey - d.y * ex;
  if (std::fabs(denom) < 1e-12) return std::numeric_limits<double>::infinity();
  const double wx = s.a.x - o.x, wy = s.a.y - o.y;
  const double t = (wx * ey - wy * ex) / denom;
  const double u = (wx * d.y - wy * d.x) / denom;
  if (t < 0.0 || u < 0.0 || u > 1.0) return std::numeric_limits<double>::infinity();
  return t;
}

// A grid of `width_m` x `height_m` at `resolution_m` with its corner at (0, 0), all cells free.
inline algos::OccupancyGrid make_free_grid(double width_m, double height_m, double resolution_m) {
  algos::OccupancyOptions o;
  o.resolution_m = resolution_m;
  algos::OccupancyGrid grid;
  const int w = static_cast<int>(std::lround(width_m / resolution_m));
  const int h = static_cast<int>(std::lround(height_m / resolution_m));
  (void)grid.reserve(o, w, h, Point2{0.0, 0.0});
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) grid.set_log_odds({x, y}, -2.0f);
  return grid;
}

// Marks every cell whose centre lies in [x0, x1] x [y0, y1] occupied.
inline void fill_box(algos::OccupancyGrid& grid, double x0, double y0, double x1, double y1) {
  for (int y = 0; y < grid.height(); ++y)
    for (int x = 0; x < grid.width(); ++x) {
      const Point2 c = grid.center_of({x, y});
      if (c.x >= x0 && c.x <= x1 && c.y >= y0 && c.y <= y1) grid.set_log_odds({x, y}, 3.0f);
    }
}

inline std::vector<Point2> straight_path(Point2 a, Point2 b, double spacing_m = 0.05) {
  std::vector<Point2> path;
  const double length = distance(a, b);
  const int n = std::max(1, static_cast<int>(std::ceil(length / spacing_m)));
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    path.push_back({a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)});
  }
  return path;
}

inline algos::Plan make_path_plan(const std::vector<Point2>& points, std::uint32_t id = 1) {
  algos::Plan plan;
  plan.reserve(points.size() + 16);
  plan.kind = algos::PlanKind::follow_path;
  for (const Point2& p : points) plan.path.push_back(p);
  plan.plan_id = id;
  plan.planner_id = 7;
  return plan;
}

inline hal::BaseLimits test_limits() {
  hal::BaseLimits l;
  l.max_linear_m_s = 0.4;
  l.max_angular_rad_s = 1.5;
  l.max_linear_accel_m_s2 = 0.5;
  l.max_angular_accel_rad_s2 = 1.5;
  l.wheel_base_m = 0.23;
  l.footprint_radius_m = 0.17;
  return l;
}

// A depth sensor of `width_px` x `height_px` over a 60-degree horizontal field of view (square
// pixels, principal point in the middle), 0.1 to 4 m, mounted 0.1 m ahead of the base centre,
// 10 Hz: one beam per column.
inline hal::DepthSensorInfo test_depth_info(int width_px, int height_px) {
  hal::DepthSensorInfo info;
  info.intrinsics.width_px = width_px;
  info.intrinsics.height_px = height_px;
  info.intrinsics.fx_px = 0.5 * width_px / std::tan(30.0 * kPi / 180.0);
  info.intrinsics.fy_px = info.intrinsics.fx_px;
  info.intrinsics.cx_px = 0.5 * width_px;
  info.intrinsics.cy_px = 0.5 * height_px;
  info.min_range_m = 0.1;
  info.max_range_m = 4.0;
  info.mount = Pose2{0.1, 0.0, 0.0};
  info.frame_rate_hz = 10.0;
  return info;
}

// The scan of a test_depth_info sensor with returns from 0.1 m; false if it does not configure.
inline bool configure_test_geometry(int width_px, int height_px, algos::ScanGeometry& geometry) {
  algos::ScanOptions options;
  options.min_range_m = 0.1;
  return static_cast<bool>(geometry.configure(test_depth_info(width_px, height_px), options));
}

// 160 beams over a 60-degree field of view, mounted 0.1 m ahead of the base centre.
inline algos::ScanGeometry test_geometry() {
  algos::ScanGeometry geometry;
  (void)configure_test_geometry(160, 120, geometry);
  return geometry;
}

// The planner's input for one tick: the pose, the measured velocity, the base's limits, the scan
// (`ranges_m`, one per beam of `geometry`) and the snapshot grid (none: nullptr).
inline algos::MotionInput motion_input(hal::TimeNs now_ns, const Pose2& pose,
                                       const hal::VelocityCommand& measured,
                                       const hal::BaseLimits& limits, const float* ranges_m,
                                       const algos::ScanGeometry& geometry,
                                       const algos::OccupancyGrid* grid) {
  algos::MotionInput in;
  in.now_ns = now_ns;
  in.pose = pose;
  in.measured_velocity = measured;
  in.limits = limits;
  in.ranges_m = ranges_m;
  in.scan_geometry = &geometry;
  in.grid = grid;
  return in;
}

// Exact unicycle integration: `pose` after driving at `linear_m_s` and `angular_rad_s` for `dt_s`.
inline Pose2 unicycle_step(Pose2 pose, double linear_m_s, double angular_rad_s, double dt_s) {
  const double v = linear_m_s, w = angular_rad_s;
  if (std::fabs(w) > 1e-12) {
    const double yaw1 = pose.yaw + w * dt_s;
    pose.x += v / w * (std::sin(yaw1) - std::sin(pose.yaw));
    pose.y -= v / w * (std::cos(yaw1) - std::cos(pose.yaw));
    pose.yaw = wrap_angle(yaw1);
  } else {
    pose.x += v * dt_s * std::cos(pose.yaw);
    pose.y += v * dt_s * std::sin(pose.yaw);
  }
  return pose;
}

struct MotionSim {
  algos::MotionPlanner planner;
  algos::OccupancyGrid grid;
  std::vector<Segment> live;  // obstacles only the live scan sees
  algos::ScanGeometry geometry = test_geometry();
  std::vector<float> ranges = std::vector<float>(160, 0.0f);
  hal::BaseLimits limits = test_limits();
  Pose2 pose;
  hal::VelocityCommand velocity;  // measured
  double slip = 1.0;              // actual = slip * command
  bool stuck = false;             // wheels do not move at all
  bool give_grid = true;
  bool map_live = false;  // integrate each scan into the grid, as the engine's mapping does
  hal::TimeNs now_ns = 1'000'000'000;
  double dt_s = 0.1;

  // Per-tick checks.
  std::size_t ticks = 0;
  std::size_t limit_violations = 0;
  std::size_t accel_violations = 0;
  double min_clearance_m = std::numeric_limits<double>::infinity();
  double integrated_yaw_rad = 0.0;
  std::vector<hal::VelocityCommand> commands;

  double obstacle_clearance(Point2 p) const {
    double best = std::numeric_limits<double>::infinity();
    for (const Segment& s : live) best = std::min(best, point_segment_distance(p, s.a, s.b));
    if (grid.cell_count() == 0) return best;
    const double r = grid.resolution_m();
    const algos::CellIndex c = grid.cell_at(p);
    const int span = static_cast<int>(std::ceil(0.6 / r));
    for (int y = c.y - span; y <= c.y + span; ++y)
      for (int x = c.x - span; x <= c.x + span; ++x) {
        if (!grid.contains({x, y}) || grid.state({x, y}) != algos::CellState::occupied) continue;
        const Point2 m = grid.center_of({x, y});
        const double dx = std::max(0.0, std::fabs(p.x - m.x) - 0.5 * r);
        const double dy = std::max(0.0, std::fabs(p.y - m.y) - 0.5 * r);
        best = std::min(best, std::hypot(dx, dy));
      }
    return best;
  }

  void cast_scan() {
    const Pose2 sensor = pose.compose(geometry.mount());
    const double max_r = geometry.options().max_range_m;
    const double min_r = geometry.options().min_range_m;
    for (std::size_t b = 0; b < geometry.beam_count(); ++b) {
      const double angle = sensor.yaw + geometry.bearing_rad(b);
      const Point2 d{std::cos(angle), std::sin(angle)};
      double hit = std::numeric_limits<double>::infinity();
      for (const Segment& s : live) hit = std::min(hit, ray_segment(sensor.position(), d, s));
      if (grid.cell_count() > 0) {
        for (double t = 0.0; t < std::min(hit, max_r); t += 0.01) {
          const algos::CellIndex c = grid.cell_at({sensor.x + t * d.x, sensor.y + t * d.y});
          if (grid.contains(c) && grid.state(c) == algos::CellState::occupied) {
            hit = std::min(hit, t);
            break;
          }
        }
      }
      ranges[b] = (hit >= min_r && hit <= max_r) ? static_cast<float>(hit) : 0.0f;
    }
  }

  hal::VelocityCommand step() {
    cast_scan();
    if (map_live) algos::integrate_scan(grid, geometry, pose, ranges.data());
    const algos::MotionInput in = motion_input(now_ns, pose, velocity, limits, ranges.data(),
                                               geometry, give_grid ? &grid : nullptr);
    const std::uint64_t emergencies = planner.status().emergency_stops;
    const hal::VelocityCommand cmd = planner.update(in);
    commands.push_back(cmd);
    ++ticks;
    const algos::MotionOptions& o = planner.options();
    const double vmax = std::min(o.max_linear_m_s, limits.max_linear_m_s);
    const double wmax = std::min(o.max_angular_rad_s, limits.max_angular_rad_s);
    if (std::fabs(cmd.linear_m_s) > vmax + 1e-9 || std::fabs(cmd.angular_rad_s) > wmax + 1e-9)
      ++limit_violations;
    const bool emergency = planner.status().emergency_stops != emergencies;
    if (!emergency && (std::fabs(cmd.linear_m_s - velocity.linear_m_s) >
                           limits.max_linear_accel_m_s2 * dt_s + 1e-9 ||
                       std::fabs(cmd.angular_rad_s - velocity.angular_rad_s) >
                           limits.max_angular_accel_rad_s2 * dt_s + 1e-9))
      ++accel_violations;
    // Exact unicycle integration of the (possibly slipping) executed command.
    const double v = stuck ? 0.0 : slip * cmd.linear_m_s;
    const double w = stuck ? 0.0 : slip * cmd.angular_rad_s;
    pose = unicycle_step(pose, v, w, dt_s);
    integrated_yaw_rad += w * dt_s;
    velocity = {v, w};
    now_ns += hal::from_seconds(dt_s);
    min_clearance_m = std::min(min_clearance_m, obstacle_clearance(pose.position()));
    return cmd;
  }

  // A free grid of `width_m` x `height_m` at 5 cm, the planner reserved with `options` and the
  // base at `start`: the set-up most tests begin with.
  Status set_up(double width_m, double height_m, const Pose2& start,
                const algos::MotionOptions& options = algos::MotionOptions{}) {
    grid = make_free_grid(width_m, height_m, 0.05);
    pose = start;
    return planner.reserve(options);
  }

  // Steps until the plan is no longer active (or max_ticks). Returns the ticks run.
  std::size_t run(std::size_t max_ticks) {
    std::size_t n = 0;
    while (n < max_ticks && planner.status().outcome == algos::MotionOutcome::active) {
      step();
      ++n;
    }
    return n;
  }
};

}  // namespace sae::test
