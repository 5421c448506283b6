#include "tools/common/alignment.hpp"

#include <algorithm>
#include <cmath>

namespace sae::tools {

Point2 Similarity2::apply(const Point2& p) const {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {scale * (c * p.x - s * p.y) + x, scale * (s * p.x + c * p.y) + y};
}

Similarity2 fit_similarity(const std::vector<Point2>& from, const std::vector<Point2>& to) {
  const std::size_t n = std::min(from.size(), to.size());
  Similarity2 out;
  if (n == 0) return out;
  double fx = 0.0, fy = 0.0, tx = 0.0, ty = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    fx += from[i].x;
    fy += from[i].y;
    tx += to[i].x;
    ty += to[i].y;
  }
  const double count = static_cast<double>(n);
  fx /= count;
  fy /= count;
  tx /= count;
  ty /= count;
  // With a = from - mean, b = to - mean: the best rotation's angle is atan2(sum a x b, sum a . b)
  // (the 2x2 case of Umeyama's SVD, reflection excluded) and the scale is the length of
  // (sum a . b, sum a x b) over sum |a|^2.
  double dot = 0.0, cross = 0.0, spread = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double ax = from[i].x - fx, ay = from[i].y - fy;
    const double bx = to[i].x - tx, by = to[i].y - ty;
    dot += ax * bx + ay * by;
    cross += ax * by - ay * bx;
    spread += ax * ax + ay * ay;
  }
  if (spread > 0.0 && (dot != 0.0 || cross != 0.0)) {
    out.yaw = std::atan2(cross, dot);
    out.scale = std::hypot(dot, cross) / spread;
  }
  const Point2 moved = out.apply({fx, fy});
  out.x = tx - moved.x;
  out.y = ty - moved.y;
  return out;
}

double rms_error_m(const std::vector<Point2>& from, const std::vector<Point2>& to,
                   const Similarity2& s) {
  return rms_distance_m(to, from, [&s](const Point2& p) { return s.apply(p); });
}

}  // namespace sae::tools
