#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/costmap.hpp"
#include "hal/support/random.hpp"
#include "tests/refusal_check.hpp"
#include "tests/test_planning_grids.hpp"

using namespace sae;
using namespace sae::algos;

TEST_CASE("costmap: one obstacle, lethal disc and gradient by hand") {
  OccupancyGrid g = test::free_grid(41, 41);
  g.set_log_odds({20, 20}, 2.0f);
  Costmap cm;
  REQUIRE(cm.reserve(CostmapOptions{}, g));
  REQUIRE(cm.build(g) == Costmap::BuildResult::built);
  // lethal radius 0.17 + 0.05 = 0.22 m = 4.4 cells: squared cell distance <= 19 is lethal.
  CHECK(cm.cost({20, 20}) == Costmap::kLethal);
  CHECK(cm.cost({24, 20}) == Costmap::kLethal);  // 0.20 m
  CHECK(cm.cost({23, 23}) == Costmap::kLethal);  // sqrt(18) = 4.24 cells
  CHECK(cm.cost({24, 22}) != Costmap::kLethal);  // sqrt(20) = 4.47 cells
  // Gradient: penalty = round(64 * (1 - (d - 0.22) / 0.25)).
  CHECK(cm.cost({25, 20}) == 56);  // d = 0.25: 64 * 0.88 = 56.32
  CHECK(cm.cost({29, 20}) == 5);   // d = 0.45: 64 * 0.08 = 5.12
  CHECK(cm.cost({30, 20}) == 0);   // d = 0.50 beyond 0.47
  CHECK(cm.cost({0, 0}) == 0);
  CHECK(cm.obstacle_distance_m({25, 20}) == Approx(0.25));
  CHECK(cm.obstacle_distance_m({23, 24}) == Approx(0.25));
  CHECK(cm.lethal({-1, 0}));
  CHECK(cm.lethal({41, 5}));
}

TEST_CASE("costmap: distance transform equals brute force on random grids") {
  Random rng(7);
  for (int trial = 0; trial < 40; ++trial) {
    const int w = 5 + static_cast<int>(rng.below(40));
    const int h = 5 + static_cast<int>(rng.below(40));
    OccupancyGrid g = test::free_grid(w, h);
    const double density = rng.uniform(0.0, 0.08);
    std::vector<CellIndex> obstacles;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (rng.bernoulli(density)) {
          g.set_log_odds({x, y}, 2.0f);
          obstacles.push_back({x, y});
        } else if (rng.bernoulli(0.2)) {
          g.set_log_odds({x, y}, 0.0f);
        }
    CostmapOptions o;
    o.unknown_factor = 0.5;
    Costmap cm;
    REQUIRE(cm.reserve(o, g));
    REQUIRE(cm.build(g) == Costmap::BuildResult::built);
    const double lethal = 0.22, band = 0.25;
    const long sat_cells = static_cast<long>(std::ceil((lethal + band) / 0.05)) + 1;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        long best = sat_cells * sat_cells;
        for (const CellIndex& ob : obstacles) {
          const long dx = ob.x - x, dy = ob.y - y;
          best = std::min(best, dx * dx + dy * dy);
        }
        const double d = std::sqrt(static_cast<double>(best)) * 0.05;
        REQUIRE(cm.obstacle_distance_m({x, y}) == Approx(d).margin(1e-12));
        int expected;
        if (d <= lethal) {
          expected = 255;
        } else {
          expected = d < lethal + band
                         ? static_cast<int>(std::round(64.0 * (1.0 - (d - lethal) / band)))
                         : 0;
          if (g.state({x, y}) == CellState::unknown) expected = std::max(expected, 32);
        }
        REQUIRE(static_cast<int>(cm.cost({x, y})) == expected);
      }
  }
}

TEST_CASE("costmap: unknown cells penalised or forbidden") {
  OccupancyGrid g = test::free_grid(30, 30);
  g.set_log_odds({3, 3}, 0.0f);
  Costmap cm;
  CostmapOptions o;
  o.unknown_factor = 1.5;
  REQUIRE(cm.reserve(o, g));
  REQUIRE(cm.build(g) == Costmap::BuildResult::built);
  CHECK(cm.cost({3, 3}) == 96);
  CHECK(cm.cost({4, 3}) == 0);
  o.unknown_traversable = false;
  REQUIRE(cm.reserve(o, g));
  REQUIRE(cm.build(g) == Costmap::BuildResult::built);
  CHECK(cm.cost({3, 3}) == Costmap::kLethal);
  CHECK(cm.cost({4, 3}) == 0);  // unknown cells are not inflated
}

TEST_CASE("costmap: rebuild reuses its storage, geometry mismatch is refused") {
  OccupancyGrid g = test::free_grid(50, 40);
  Costmap cm;
  Costmap unreserved;
  CHECK(unreserved.build(g) == Costmap::BuildResult::not_reserved);
  REQUIRE(cm.reserve(CostmapOptions{}, g));
  REQUIRE(cm.build(g) == Costmap::BuildResult::built);
  const std::uint8_t* before = cm.costs().data();
  const std::size_t capacity = cm.costs().capacity();
  g.set_log_odds({10, 10}, 2.0f);
  REQUIRE(cm.build(g) == Costmap::BuildResult::built);
  CHECK(cm.costs().data() == before);
  CHECK(cm.costs().capacity() == capacity);
  CHECK(cm.cost({10, 10}) == Costmap::kLethal);
  g.set_log_odds({10, 10}, -2.0f);
  REQUIRE(cm.build(g) == Costmap::BuildResult::built);
  CHECK(cm.cost({10, 10}) == 0);
  OccupancyGrid other = test::free_grid(51, 40);
  CHECK(cm.build(other) == Costmap::BuildResult::size_mismatch);
  CHECK(Costmap::bytes_required(CostmapOptions{}, 50, 40, 0.05) >= 50 * 40 * 5);
}

TEST_CASE("costmap: options validation names the field") {
  CostmapOptions o;
  o.footprint_radius_m = -0.1;
  o.unknown_factor = std::nan("");
  test::check_refusal_names(o.validate(), {"footprint_radius_m", "unknown_factor"});
  Costmap cm;
  CHECK_FALSE(cm.reserve(o, 10, 10, 0.05));
  CHECK_FALSE(cm.reserve(CostmapOptions{}, 0, 10, 0.05));
  CHECK(CostmapOptions{}.validate());
}

TEST_CASE(
    "costmap: squared distances are exact up to a band of 255 cells, a wider band is refused") {
  // At 1/32 m a band of 2 + 1 + 4.9375 m is 254 cells, so the transform saturates at 255 cells
  // (255^2 = 65 025, the largest squared distance the 16-bit record holds).
  const double res = 0.03125;
  OccupancyGrid g = test::free_grid(600, 1, res);
  g.set_log_odds({0, 0}, 2.0f);
  CostmapOptions o;
  o.footprint_radius_m = 2.0;
  o.inflation_margin_m = 1.0;
  o.gradient_distance_m = 4.9375;
  Costmap cm;
  REQUIRE(cm.reserve(o, g));
  REQUIRE(cm.build(g) == Costmap::BuildResult::built);
  CHECK(cm.obstacle_distance_m({254, 0}) == 254 * res);
  CHECK(cm.obstacle_distance_m({255, 0}) == 255 * res);
  CHECK(cm.obstacle_distance_m({400, 0}) == 255 * res);  // saturated
  CHECK(cm.cost({96, 0}) == Costmap::kLethal);           // 3.0 m: the lethal radius
  CHECK(cm.cost({97, 0}) != Costmap::kLethal);
  CHECK(cm.cost({400, 0}) == 0);
  // The incremental update writes the same distances.
  Costmap incremental;
  REQUIRE(incremental.reserve(o, g));
  REQUIRE(incremental.update(g, CellBox{0, 0, 599, 0}) == Costmap::BuildResult::built);
  for (int x : {1, 96, 97, 200, 254, 255, 599})
    CHECK(incremental.obstacle_distance_m({x, 0}) == cm.obstacle_distance_m({x, 0}));
  o.gradient_distance_m = 5.0;  // 256 cells, saturating at 257
  const Status refused = cm.reserve(o, g);
  REQUIRE_FALSE(refused);
  CHECK(refused.message().find("257 cells") != std::string::npos);
}
