// Tests of QuickHull (algos/geometry/convex_hull.hpp) against a brute-force O(n^3) oracle and
// hand-worked cases.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <vector>

#include "algos/geometry/convex_hull.hpp"
#include "algos/geometry/orientation.hpp"
#include "hal/support/random.hpp"

using sae::Point2;
using sae::algos::ConvexHull;
using sae::algos::ConvexHullOptions;
using sae::algos::HullOutcome;

namespace {

bool same(const Point2& a, const Point2& b) { return a.x == b.x && a.y == b.y; }

// Oracle: an ordered pair (i, j) of distinct points is a counter-clockwise hull edge when no
// point lies strictly right of i->j and every point on the line lies within the closed segment.
// Plain double cross products: exact for the small-integer inputs, and correct for generic real
// inputs except within rounding of a degeneracy (which uniform random points do not hit).
std::vector<Point2> brute_force_hull(const std::vector<Point2>& input) {
  std::vector<Point2> u;
  for (const Point2& p : input) {
    bool seen = false;
    for (const Point2& q : u) seen = seen || same(p, q);
    if (!seen) u.push_back(p);
  }
  if (u.size() <= 1) return u;
  auto cross = [](const Point2& a, const Point2& b, const Point2& c) {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
  };
  const std::size_t n = u.size();
  std::vector<int> next(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      if (i == j) continue;
      bool edge = true;
      for (std::size_t k = 0; k < n && edge; ++k) {
        const double c = cross(u[i], u[j], u[k]);
        if (c < 0.0) edge = false;
        if (c == 0.0) {
          const bool inside_x =
              std::fmin(u[i].x, u[j].x) <= u[k].x && u[k].x <= std::fmax(u[i].x, u[j].x);
          const bool inside_y =
              std::fmin(u[i].y, u[j].y) <= u[k].y && u[k].y <= std::fmax(u[i].y, u[j].y);
          if (!inside_x || !inside_y) edge = false;
        }
      }
      if (edge) next[i] = static_cast<int>(j);
    }
  }
  int start = -1;
  for (std::size_t i = 0; i < n; ++i) {
    if (next[i] < 0) continue;
    if (start < 0 || u[i].y < u[start].y || (u[i].y == u[start].y && u[i].x < u[start].x))
      start = static_cast<int>(i);
  }
  std::vector<Point2> hull;
  int at = start;
  do {
    hull.push_back(u[at]);
    at = next[at];
  } while (at != start && hull.size() <= n);
  return hull;
}

std::vector<Point2> vertices_of(const ConvexHull& hull) {
  std::vector<Point2> out;
  for (std::size_t i = 0; i < hull.size(); ++i) out.push_back(hull.vertex(i));
  return out;
}

// Checks the hull against the oracle, and the reported indices against the input (smallest
// index among duplicates).
void check_against_oracle(ConvexHull& hull, const std::vector<Point2>& points) {
  REQUIRE(hull.compute(points.data(), points.size()) == HullOutcome::ok);
  const std::vector<Point2> expected = brute_force_hull(points);
  const std::vector<Point2> actual = vertices_of(hull);
  REQUIRE(actual.size() == expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    CHECK(actual[i].x == expected[i].x);
    CHECK(actual[i].y == expected[i].y);
    const std::uint32_t index = hull.index(i);
    REQUIRE(index < points.size());
    CHECK(same(points[index], actual[i]));
    for (std::uint32_t earlier = 0; earlier < index; ++earlier)
      CHECK_FALSE(same(points[earlier], actual[i]));
  }
}

ConvexHull reserved_hull(std::size_t max_points = 4096) {
  ConvexHull hull;
  ConvexHullOptions options;
  options.max_points = max_points;
  REQUIRE(hull.reserve(options).is_ok());
  return hull;
}

}  // namespace

TEST_CASE("oracle self-check on a hand-worked square with edge and interior points") {
  // Corners (0,0) (2,0) (2,2) (0,2); (1,0) and (2,1) on edges; (1,1) inside.
  const std::vector<Point2> points = {{1, 1}, {2, 2}, {1, 0}, {0, 2}, {2, 0}, {2, 1}, {0, 0}};
  const std::vector<Point2> expected = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  const std::vector<Point2> oracle = brute_force_hull(points);
  REQUIRE(oracle.size() == 4);
  for (std::size_t i = 0; i < 4; ++i) CHECK(same(oracle[i], expected[i]));

  ConvexHull hull = reserved_hull();
  REQUIRE(hull.compute(points.data(), points.size()) == HullOutcome::ok);
  REQUIRE(hull.size() == 4);
  // Input indices of (0,0) (2,0) (2,2) (0,2).
  CHECK(hull.index(0) == 6);
  CHECK(hull.index(1) == 4);
  CHECK(hull.index(2) == 1);
  CHECK(hull.index(3) == 3);
}

TEST_CASE("degenerate inputs: empty, one point, duplicates, collinear") {
  ConvexHull hull = reserved_hull();
  SECTION("empty") {
    CHECK(hull.compute(nullptr, 0) == HullOutcome::ok);
    CHECK(hull.empty());
  }
  SECTION("one point") {
    const Point2 p{3.5, -1.0};
    CHECK(hull.compute(&p, 1) == HullOutcome::ok);
    REQUIRE(hull.size() == 1);
    CHECK(same(hull.vertex(0), p));
    CHECK(hull.clockwise_index(0) == 0);
  }
  SECTION("all duplicates: one vertex, the first index") {
    const std::vector<Point2> points(7, Point2{2.0, 2.0});
    CHECK(hull.compute(points.data(), points.size()) == HullOutcome::ok);
    REQUIRE(hull.size() == 1);
    CHECK(hull.index(0) == 0);
  }
  SECTION("collinear on a diagonal with duplicates: the two extremes, lowest first") {
    const std::vector<Point2> points = {{2, 2}, {4, 4}, {1, 1}, {4, 4}, {3, 3}, {1, 1}, {0.5, 0.5}};
    CHECK(hull.compute(points.data(), points.size()) == HullOutcome::ok);
    REQUIRE(hull.size() == 2);
    CHECK(same(hull.vertex(0), {0.5, 0.5}));
    CHECK(same(hull.vertex(1), {4, 4}));
    CHECK(hull.index(1) == 1);  // the first of the two (4, 4)
  }
  SECTION("collinear vertical and horizontal") {
    const std::vector<Point2> vertical = {{1, 5}, {1, -2}, {1, 0}, {1, 3}};
    CHECK(hull.compute(vertical.data(), vertical.size()) == HullOutcome::ok);
    REQUIRE(hull.size() == 2);
    CHECK(same(hull.vertex(0), {1, -2}));
    CHECK(same(hull.vertex(1), {1, 5}));
    const std::vector<Point2> horizontal = {{3, 0}, {-1, 0}, {0, 0}, {7, 0}, {-1, 0}};
    CHECK(hull.compute(horizontal.data(), horizontal.size()) == HullOutcome::ok);
    REQUIRE(hull.size() == 2);
    CHECK(same(hull.vertex(0), {-1, 0}));
    CHECK(hull.index(0) == 1);
    CHECK(same(hull.vertex(1), {7, 0}));
  }
  SECTION("a triangle given clockwise comes out counter-clockwise from the lowest") {
    const std::vector<Point2> points = {{0, 3}, {4, 1}, {1, 0}};
    CHECK(hull.compute(points.data(), points.size()) == HullOutcome::ok);
    REQUIRE(hull.size() == 3);
    CHECK(hull.index(0) == 2);
    CHECK(hull.index(1) == 1);
    CHECK(hull.index(2) == 0);
  }
  SECTION("a grid: only the four corners") {
    std::vector<Point2> grid;
    for (int i = 0; i < 30; ++i)
      for (int j = 0; j < 20; ++j) grid.push_back({0.5 * i, 0.25 * j});
    CHECK(hull.compute(grid.data(), grid.size()) == HullOutcome::ok);
    REQUIRE(hull.size() == 4);
    CHECK(same(hull.vertex(0), {0, 0}));
    CHECK(same(hull.vertex(1), {14.5, 0}));
    CHECK(same(hull.vertex(2), {14.5, 4.75}));
    CHECK(same(hull.vertex(3), {0, 4.75}));
  }
}

TEST_CASE("random integer-grid sets (many collinear points and duplicates) match the oracle") {
  sae::Random random(20261212);
  ConvexHull hull = reserved_hull(64);
  for (int trial = 0; trial < 400; ++trial) {
    const std::size_t count = static_cast<std::size_t>(random.below(41));
    const int span = 1 + static_cast<int>(random.below(6));  // coordinates in [-span, span]
    std::vector<Point2> points;
    for (std::size_t i = 0; i < count; ++i) {
      points.push_back({static_cast<double>(static_cast<int>(random.below(2 * span + 1)) - span),
                        static_cast<double>(static_cast<int>(random.below(2 * span + 1)) - span)});
    }
    INFO("trial " << trial << " with " << count << " points");
    check_against_oracle(hull, points);
  }
}

TEST_CASE("random real-valued sets and points on a circle match the oracle") {
  sae::Random random(7);
  ConvexHull hull = reserved_hull(512);
  for (int trial = 0; trial < 60; ++trial) {
    const std::size_t count = 1 + static_cast<std::size_t>(random.below(200));
    std::vector<Point2> points;
    for (std::size_t i = 0; i < count; ++i)
      points.push_back({random.uniform(-10.0, 10.0), random.uniform(-3.0, 25.0)});
    INFO("trial " << trial);
    check_against_oracle(hull, points);
  }
  std::vector<Point2> circle;
  for (int i = 0; i < 90; ++i) {
    const double angle = 2.0 * sae::kPi * i / 90.0;
    circle.push_back({5.0 * std::cos(angle), 5.0 * std::sin(angle)});
  }
  // Exactly at capacity with every point a corner: the stack and chain bounds are tight here.
  ConvexHull exact_fit = reserved_hull(90);
  check_against_oracle(exact_fit, circle);
  CHECK(exact_fit.size() == 90);
  circle.push_back({0.0, 0.0});
  check_against_oracle(hull, circle);
  CHECK(hull.size() == 90);
}

TEST_CASE("side-of-line decisions are exact where rounded cross products fail") {
  // (12,12) and (24,24) lie on y = x. c is 2^-53 above the line: a rounded cross product
  // (b - a) x (c - a) loses that bit (c.y - 12 rounds to -11.5) and calls c collinear; exactly,
  // the sign is sign(c.y - c.x) > 0, so the hull is a sliver triangle.
  const double tiny = std::ldexp(1.0, -53);
  const Point2 a{12.0, 12.0}, b{24.0, 24.0}, above{0.5, 0.5 + tiny}, below{0.5 + 2 * tiny, 0.5};
  const double naive = (b.x - a.x) * (above.y - a.y) - (b.y - a.y) * (above.x - a.x);
  REQUIRE(naive == 0.0);  // the failure being guarded against
  CHECK(sae::algos::orientation_sign(a, b, above) == 1);
  CHECK(sae::algos::orientation_sign(a, b, below) == -1);
  CHECK(sae::algos::orientation_sign(a, b, Point2{0.5, 0.5}) == 0);

  ConvexHull hull = reserved_hull();
  const std::vector<Point2> sliver = {a, b, above};
  REQUIRE(hull.compute(sliver.data(), sliver.size()) == HullOutcome::ok);
  CHECK(hull.size() == 3);
  const std::vector<Point2> line = {a, b, Point2{0.5, 0.5}};
  REQUIRE(hull.compute(line.data(), line.size()) == HullOutcome::ok);
  CHECK(hull.size() == 2);

  // Farthest-point comparison: x1 exceeds x2's distance from the line by one bit.
  CHECK(sae::algos::compare_left_distance(a, b, Point2{0.5, 1.5 + 2 * tiny}, Point2{0.5, 1.5}) ==
        1);
  CHECK(sae::algos::compare_left_distance(a, b, Point2{0.5, 1.5}, Point2{1.5, 2.5}) == 0);
}

TEST_CASE("clockwise order starts at the same vertex and runs the other way") {
  ConvexHull hull = reserved_hull();
  const std::vector<Point2> points = {{0, 0}, {3, 0}, {4, 2}, {2, 4}, {-1, 2}, {1, 1}};
  REQUIRE(hull.compute(points.data(), points.size()) == HullOutcome::ok);
  REQUIRE(hull.size() == 5);
  const std::uint32_t ccw[] = {0, 1, 2, 3, 4};
  const std::uint32_t cw[] = {0, 4, 3, 2, 1};
  for (std::size_t i = 0; i < 5; ++i) {
    CHECK(hull.index(i) == ccw[i]);
    CHECK(hull.clockwise_index(i) == cw[i]);
    CHECK(same(hull.clockwise_vertex(i), points[cw[i]]));
  }
  // Each clockwise triple turns right.
  for (std::size_t i = 0; i < 5; ++i)
    CHECK(sae::algos::orientation_sign(hull.clockwise_vertex(i), hull.clockwise_vertex((i + 1) % 5),
                                       hull.clockwise_vertex((i + 2) % 5)) == -1);
}

TEST_CASE("results are deterministic and independent of input order") {
  sae::Random random(99);
  std::vector<Point2> points;
  for (int i = 0; i < 300; ++i)
    points.push_back(
        {std::floor(random.uniform(0.0, 12.0)), std::floor(random.uniform(0.0, 12.0))});
  ConvexHull first = reserved_hull(), second = reserved_hull();
  REQUIRE(first.compute(points.data(), points.size()) == HullOutcome::ok);
  REQUIRE(second.compute(points.data(), points.size()) == HullOutcome::ok);
  REQUIRE(first.size() == second.size());
  for (std::size_t i = 0; i < first.size(); ++i) CHECK(first.index(i) == second.index(i));

  std::vector<Point2> reversed(points.rbegin(), points.rend());
  REQUIRE(second.compute(reversed.data(), reversed.size()) == HullOutcome::ok);
  REQUIRE(first.size() == second.size());
  for (std::size_t i = 0; i < first.size(); ++i) CHECK(same(first.vertex(i), second.vertex(i)));
}

TEST_CASE("capacity, bad points and bad options are defined outcomes") {
  ConvexHull unreserved;
  const Point2 p{1, 1};
  CHECK(unreserved.compute(&p, 1) == HullOutcome::not_reserved);

  ConvexHull hull = reserved_hull(4);
  const std::vector<Point2> five = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0.5}};
  CHECK(hull.compute(five.data(), 4) == HullOutcome::ok);
  CHECK(hull.size() == 4);
  CHECK(hull.compute(five.data(), 5) == HullOutcome::too_many_points);
  CHECK(hull.empty());

  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Point2> with_nan = {{0, 0}, {1, 0}, {nan, 1}};
  CHECK(hull.compute(with_nan.data(), with_nan.size()) == HullOutcome::invalid_point);
  CHECK(hull.invalid_point_index() == 2);
  const std::vector<Point2> too_far = {{0, 0}, {2e6, 0}};
  CHECK(hull.compute(too_far.data(), too_far.size()) == HullOutcome::invalid_point);
  CHECK(hull.invalid_point_index() == 1);
  const std::vector<Point2> too_small = {{1e-120, 0}};
  CHECK(hull.compute(too_small.data(), too_small.size()) == HullOutcome::invalid_point);
  CHECK(hull.empty());

  ConvexHullOptions options;
  options.max_points = 0;
  options.max_abs_coordinate_m = 1e200;
  const sae::Status status = options.validate();
  REQUIRE_FALSE(status.is_ok());
  CHECK(status.message().find("max_points") != std::string::npos);
  CHECK(status.message().find("max_abs_coordinate_m") != std::string::npos);
  ConvexHull refused;
  CHECK_FALSE(refused.reserve(options).is_ok());
}

TEST_CASE("bytes_required counts every buffer reserve() sizes") {
  ConvexHullOptions options;
  options.max_points = 1000;
  // work and output indices (4 bytes each), the chain (n + 1), the stack (16-byte segments, n + 2),
  // the output points (16 bytes each).
  CHECK(ConvexHull::bytes_required(options) == 2 * 4 * 1000 + 4 * 1001 + 16 * 1002 + 16 * 1000);
}
