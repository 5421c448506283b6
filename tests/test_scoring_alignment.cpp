// The best-fit similarity (tools/common/alignment) and the map accuracy scored through it
// (tools/common/scoring): a map that is a uniformly scaled copy of the home, as a wheel-scale bias
// makes it, scores ~1 after alignment and far less raw.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "platform/sim/world.hpp"
#include "tools/common/alignment.hpp"
#include "tools/common/scoring.hpp"

using namespace sae;

namespace {
Point2 by_hand(double scale, double yaw, double tx, double ty, const Point2& p) {
  return {scale * (std::cos(yaw) * p.x - std::sin(yaw) * p.y) + tx,
          scale * (std::sin(yaw) * p.x + std::cos(yaw) * p.y) + ty};
}
}  // namespace

TEST_CASE("similarity: an exact scaled, rotated and shifted copy is recovered") {
  const std::vector<Point2> from = {{0.0, 0.0}, {2.0, 0.0}, {2.0, 1.0}, {-1.0, 3.0}, {0.5, -2.0}};
  std::vector<Point2> to;
  for (const Point2& p : from) to.push_back(by_hand(1.05, 0.3, 1.0, -2.0, p));
  const tools::Similarity2 s = tools::fit_similarity(from, to);
  CHECK(s.scale == Approx(1.05).epsilon(1e-12));
  CHECK(s.yaw == Approx(0.3).epsilon(1e-12));
  CHECK(s.x == Approx(1.0).epsilon(1e-12));
  CHECK(s.y == Approx(-2.0).epsilon(1e-12));
  CHECK(tools::rms_error_m(from, to, s) < 1e-12);
  // Without the fit the error is what it is by hand at the first point: |(1, -2)|.
  CHECK(tools::rms_error_m({from[0]}, {to[0]}, tools::Similarity2{}) ==
        Approx(std::sqrt(5.0)).epsilon(1e-12));
}

TEST_CASE("similarity: noise-free symmetric case worked by hand") {
  // A unit square and the same square twice as large about its centre (0.5, 0.5): scale 2, no
  // rotation, translation (0.5, 0.5) - 2 (0.5, 0.5) = (-0.5, -0.5).
  const std::vector<Point2> from = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const std::vector<Point2> to = {{-0.5, -0.5}, {1.5, -0.5}, {1.5, 1.5}, {-0.5, 1.5}};
  const tools::Similarity2 s = tools::fit_similarity(from, to);
  CHECK(s.scale == Approx(2.0));
  CHECK(s.yaw == Approx(0.0).margin(1e-15));
  CHECK(s.x == Approx(-0.5));
  CHECK(s.y == Approx(-0.5));
}

TEST_CASE("similarity: nothing to fit a scale from gives the translation alone") {
  const tools::Similarity2 none = tools::fit_similarity({}, {});
  CHECK(none.scale == 1.0);
  CHECK(none.x == 0.0);
  const tools::Similarity2 one = tools::fit_similarity({{1.0, 2.0}}, {{4.0, 6.0}});
  CHECK(one.scale == 1.0);
  CHECK(one.yaw == 0.0);
  CHECK(one.x == 3.0);
  CHECK(one.y == 4.0);
  const tools::Similarity2 same =
      tools::fit_similarity({{1.0, 1.0}, {1.0, 1.0}}, {{0.0, 0.0}, {2.0, 0.0}});
  CHECK(same.scale == 1.0);
  CHECK(same.x == 0.0);
  CHECK(same.y == -1.0);
}

TEST_CASE("map_accuracy_aligned: a map scaled by 0.9 scores ~1 after alignment, less raw") {
  // A 4 m x 4 m room at 5 cm, start at its centre. The map holds the walls' inner faces shrunk
  // by 0.9 about the start (every wall 0.2 m inside the room at its middle, 0.28 m at the
  // corners: beyond the 2-cell = 0.1 m tolerance everywhere), and the keyframes the same
  // shrunk copy of a true square path.
  const sim::World world = sim::make_rectangle_room(4.0, 4.0, 0.05, 0.2);
  const double shrink = 0.9;
  algos::OccupancyOptions options;
  options.resolution_m = 0.05;
  algos::OccupancyGrid map;
  REQUIRE(map.reserve(options, 120, 120, Point2{-3.0, -3.0}));
  const Pose2 to_map = world.start.inverse();
  int wall_cells = 0;
  for (int row = 0; row < world.height; ++row)
    for (int column = 0; column < world.width; ++column) {
      if (!world.occupied_cell(column, row)) continue;
      // Only obstacle cells with a free 4-neighbour: the inner faces.
      const bool face =
          !world.occupied_cell(column + 1, row) || !world.occupied_cell(column - 1, row) ||
          !world.occupied_cell(column, row + 1) || !world.occupied_cell(column, row - 1);
      if (!face) continue;
      const Point2 truth_map = to_map.transform(world.center_of(column, row));
      map.set_log_odds(map.cell_at({shrink * truth_map.x, shrink * truth_map.y}), 2.0f);
      ++wall_cells;
    }
  REQUIRE(wall_cells > 300);
  std::vector<Point2> true_keyframes, believed_keyframes;
  for (int k = 0; k < 40; ++k) {
    const double t = k / 10.0;  // four sides of a 2 m square about the start
    const Point2 p = k < 10   ? Point2{-1.0 + 2.0 * t, -1.0}
                     : k < 20 ? Point2{1.0, -1.0 + 2.0 * (t - 1.0)}
                     : k < 30 ? Point2{1.0 - 2.0 * (t - 2.0), 1.0}
                              : Point2{-1.0, 1.0 - 2.0 * (t - 3.0)};
    true_keyframes.push_back(p);
    believed_keyframes.push_back({shrink * p.x, shrink * p.y});
  }
  const tools::Similarity2 fit = tools::fit_similarity(believed_keyframes, true_keyframes);
  CHECK(fit.scale == Approx(1.0 / shrink).epsilon(1e-12));
  CHECK(std::hypot(fit.x, fit.y) < 1e-12);

  const double raw = tools::map_accuracy(world, map, 2);
  const double aligned = tools::map_accuracy_aligned(world, map, 2, fit);
  CHECK(raw < 0.05);
  // Rounding each shrunk face point to a map cell and back moves it by at most half a cell
  // diagonal times 1/0.9 (0.039 m), inside the 0.1 m tolerance: every cell scores.
  CHECK(aligned == 1.0);
  // The identity alignment is the raw figure.
  CHECK(tools::map_accuracy_aligned(world, map, 2, tools::Similarity2{}) == raw);
}
