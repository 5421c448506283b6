#pragma once
// Small numeric helpers the motion planner's files share (motion_planner.cpp, dynamic_window.cpp,
// path_follower.cpp, local_clearance_field.cpp). Internal to algos/motion: not part of its API.
#include <algorithm>
#include <cmath>
#include <limits>

#include "hal/support/deterministic_math.hpp"
#include "hal/support/pose2.hpp"

namespace sae::algos::motion_detail {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

inline bool finite(double value) { return std::isfinite(value); }

inline double clamp(double value, double lo, double hi) {
  return std::min(std::max(value, lo), hi);
}

inline double squared_distance(Point2 a, Point2 b) {
  const double dx = a.x - b.x, dy = a.y - b.y;
  return dx * dx + dy * dy;
}

inline double point_segment_distance(Point2 p, Point2 a, Point2 b) {
  const double ex = b.x - a.x, ey = b.y - a.y;
  const double length_squared = ex * ex + ey * ey;
  double t = 0.0;
  if (length_squared > 1e-18)
    t = clamp(((p.x - a.x) * ex + (p.y - a.y) * ey) / length_squared, 0.0, 1.0);
  return sae::length(p.x - (a.x + t * ex), p.y - (a.y + t * ey));
}

// Moves `value` toward `target` by at most `step`.
inline double approach(double value, double target, double step) {
  return clamp(target, value - step, value + step);
}

}  // namespace sae::algos::motion_detail
