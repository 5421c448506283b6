#pragma once
// Best-fit 2D similarity (scale, rotation, translation) between two point sets, Umeyama's closed
// form (IEEE PAMI 13(4), 1991) without reflections: the scoring side's answer to "how good is the
// map up to a uniform scale", which a wheel-scale bias produces and no loop closure can see.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "hal/support/pose2.hpp"

namespace sae::tools {

// p -> scale * R(yaw) * p + (x, y).
struct Similarity2 {
  double scale = 1.0;
  double yaw = 0.0;
  double x = 0.0;
  double y = 0.0;
  Point2 apply(const Point2& p) const;
};

// The similarity that minimises sum |to_i - S(from_i)|^2 over the first min(sizes) pairs. Fewer
// than two pairs, or every `from` point at one place, leave nothing to fit a scale or rotation
// from: the result is then the translation between the means alone (scale 1, yaw 0).
Similarity2 fit_similarity(const std::vector<Point2>& from, const std::vector<Point2>& to);

// RMS of |fixed_i - map(moving_i)| over the first min(sizes) pairs (0 for no pairs): the error
// of a point set or a trajectory against another once one is carried into the other's frame
// (rms_error_m, scoring's ATE).
template <class Fixed, class Moving, class Map>
double rms_distance_m(const std::vector<Fixed>& fixed, const std::vector<Moving>& moving,
                      const Map& map) {
  const std::size_t n = std::min(fixed.size(), moving.size());
  if (n == 0) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto p = map(moving[i]);
    const double dx = fixed[i].x - p.x, dy = fixed[i].y - p.y;
    sum += dx * dx + dy * dy;
  }
  return std::sqrt(sum / static_cast<double>(n));
}

// RMS of |to_i - S(from_i)| over the first min(sizes) pairs (0 for no pairs).
double rms_error_m(const std::vector<Point2>& from, const std::vector<Point2>& to,
                   const Similarity2& s);

}  // namespace sae::tools
