// Fuzz harness for QuickHull (algos/geometry/convex_hull.hpp). Input bytes:
//   byte 0: mode. Even: points are pairs of little-endian int16 scaled by 1/64 (exact grid values,
//           many collinear and duplicate points). Odd: points are pairs of raw IEEE doubles
//           (NaN, inf, huge and tiny values included), which the hull must refuse or handle.
//   rest:   the points, as many whole ones as fit (at most kMaxPoints).
// Invariants (abort() on violation): the outcome matches the input's validity; every vertex is an
// input point; vertices are distinct and strictly convex counter-clockwise; every input point is
// inside or on the hull; vertex 0 is the lowest then leftmost; degenerate sizes are right; a
// second run gives identical indices.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "algos/geometry/convex_hull.hpp"
#include "algos/geometry/orientation.hpp"

namespace {

constexpr std::size_t kMaxPoints = 512;

void require(bool condition) {
  if (!condition) std::abort();
}

// Exact integer orientation on the int16 grid (independent of the library's predicate).
int grid_orientation(const std::int32_t* a, const std::int32_t* b, const std::int32_t* c) {
  const std::int64_t value = static_cast<std::int64_t>(b[0] - a[0]) * (c[1] - a[1]) -
                             static_cast<std::int64_t>(b[1] - a[1]) * (c[0] - a[0]);
  return (value > 0) - (value < 0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const bool raw_doubles = (data[0] & 1) != 0;
  const std::size_t point_bytes = raw_doubles ? 16 : 4;
  std::size_t count = (size - 1) / point_bytes;
  if (count > kMaxPoints) count = kMaxPoints;

  std::vector<sae::Point2> points(count);
  std::vector<std::int32_t> grid(2 * count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::uint8_t* at = data + 1 + i * point_bytes;
    if (raw_doubles) {
      std::memcpy(&points[i].x, at, 8);
      std::memcpy(&points[i].y, at + 8, 8);
    } else {
      std::int16_t x, y;
      std::memcpy(&x, at, 2);
      std::memcpy(&y, at + 2, 2);
      grid[2 * i] = x;
      grid[2 * i + 1] = y;
      points[i] = {x / 64.0, y / 64.0};
    }
  }

  static sae::algos::ConvexHull hull;
  static sae::algos::ConvexHull second;
  static bool reserved = false;
  if (!reserved) {
    sae::algos::ConvexHullOptions options;
    options.max_points = kMaxPoints;
    require(hull.reserve(options).is_ok());
    require(second.reserve(options).is_ok());
    reserved = true;
  }
  const sae::algos::HullOutcome outcome = hull.compute(points.data(), count);

  bool all_valid = true;
  for (const sae::Point2& p : points) {
    for (double v : {p.x, p.y}) {
      const bool valid = sae::algos::in_exact_range(v) && (v <= 1e6 && v >= -1e6);
      all_valid = all_valid && valid;
    }
  }
  if (!all_valid) {
    require(outcome == sae::algos::HullOutcome::invalid_point);
    require(hull.empty());
    return 0;
  }
  require(outcome == sae::algos::HullOutcome::ok);

  const std::size_t n = hull.size();
  require((n == 0) == (count == 0));
  for (std::size_t i = 0; i < n; ++i) {
    require(hull.index(i) < count);
    const sae::Point2& v = hull.vertex(i);
    const sae::Point2& source = points[hull.index(i)];
    require(v.x == source.x && v.y == source.y);
    for (std::size_t j = 0; j < i; ++j)
      require(!(v.x == hull.vertex(j).x && v.y == hull.vertex(j).y));
  }
  if (n > 0) {
    const sae::Point2& start = hull.vertex(0);
    for (const sae::Point2& p : points)
      require(p.y > start.y || (p.y == start.y && p.x >= start.x));
  }

  auto orientation = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    if (!raw_doubles) return grid_orientation(&grid[2 * a], &grid[2 * b], &grid[2 * c]);
    return sae::algos::orientation_sign(points[a], points[b], points[c]);
  };
  if (n == 1) {
    for (const sae::Point2& p : points) require(p.x == hull.vertex(0).x && p.y == hull.vertex(0).y);
  } else if (n == 2) {
    // All collinear, and every point between the two extremes.
    const sae::Point2& a = hull.vertex(0);
    const sae::Point2& b = hull.vertex(1);
    for (std::uint32_t k = 0; k < count; ++k) {
      require(orientation(hull.index(0), hull.index(1), k) == 0);
      const sae::Point2& p = points[k];
      require((p.x - a.x) * (b.x - a.x) >= 0 || p.x == a.x);
      require((p.x - b.x) * (a.x - b.x) >= 0 || p.x == b.x);
      require((p.y - a.y) * (b.y - a.y) >= 0 || p.y == a.y);
      require((p.y - b.y) * (a.y - b.y) >= 0 || p.y == b.y);
    }
  } else if (n >= 3) {
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t a = hull.index(i), b = hull.index((i + 1) % n);
      require(orientation(a, b, hull.index((i + 2) % n)) > 0);  // strictly convex, CCW
      for (std::uint32_t k = 0; k < count; ++k) require(orientation(a, b, k) >= 0);
    }
  }

  require(second.compute(points.data(), count) == outcome);
  require(second.size() == n);
  for (std::size_t i = 0; i < n; ++i) require(second.index(i) == hull.index(i));
  return 0;
}
