#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <tuple>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/frontier_detector.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/random.hpp"
#include "tests/test_planning_grids.hpp"

using namespace sae;
using namespace sae::algos;

namespace {
// What identifies a frontier and what is derived from its cells, sorted by identity. Centroid
// and anchor are rounded to 1e-9 m: a carried-over frontier may have summed its cells in another
// order.
using FrontierSummary = std::tuple<std::uint32_t, std::uint32_t, long long, long long, long long,
                                   long long, int, int, int, int>;
std::vector<FrontierSummary> by_identity(const FrontierDetector& d) {
  const auto nano = [](double v) { return std::llround(v * 1e9); };
  std::vector<FrontierSummary> out;
  for (const Frontier& f : d.frontiers())
    out.emplace_back(f.min_cell_index, f.cell_count, nano(f.centroid.x), nano(f.centroid.y),
                     nano(f.anchor.x), nano(f.anchor.y), f.bounds.min_x, f.bounds.min_y,
                     f.bounds.max_x, f.bounds.max_y);
  std::sort(out.begin(), out.end());
  return out;
}

// Ground-truth world: 12 m x 8 m at 5 cm, four rooms, doors, a few pieces of furniture.
struct World {
  int w = 240, h = 160;
  std::vector<char> occupied;
  World() : occupied(static_cast<std::size_t>(240 * 160), 0) {
    const auto wall = [&](int x0, int y0, int x1, int y1) {
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) occupied[static_cast<std::size_t>(y * w + x)] = 1;
    };
    const auto door = [&](int x0, int y0, int x1, int y1) {
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) occupied[static_cast<std::size_t>(y * w + x)] = 0;
    };
    wall(0, 0, 239, 1);
    wall(0, 158, 239, 159);
    wall(0, 0, 1, 159);
    wall(238, 0, 239, 159);
    wall(120, 0, 121, 159);  // vertical split
    wall(0, 80, 239, 81);    // horizontal split
    door(120, 30, 121, 47);
    door(120, 110, 121, 127);
    door(40, 80, 57, 81);
    door(170, 80, 187, 81);
    wall(60, 30, 75, 45);  // furniture
    wall(180, 120, 200, 125);
    wall(30, 120, 31, 150);  // a thin, diagonal-free partition
  }
  bool at(int x, int y) const {
    return x < 0 || y < 0 || x >= w || y >= h || occupied[static_cast<std::size_t>(y * w + x)];
  }
};

// A fan of narrow-FoV beams from `pose` that maps `world` into `map`; the box of touched cells.
CellBox scan(OccupancyGrid& map, const World& world, const Pose2& pose, double fov_rad,
             double range_m, int beams) {
  return test::cast_beams(
      map, [&world](CellIndex c) { return world.at(c.x, c.y); }, pose, fov_rad, range_m, beams);
}
}  // namespace

TEST_CASE("incremental frontier detection equals full detection while a robot sweeps a home") {
  const World world;
  OccupancyGrid map = test::unknown_grid(world.w, world.h);
  FrontierOptions o;
  o.min_frontier_size_m = 0.3;
  o.max_frontiers = 200;
  o.max_frontier_cells = 20000;
  FrontierDetector incremental, full;
  REQUIRE(incremental.reserve(o, world.w, world.h));
  REQUIRE(full.reserve(o, world.w, world.h));

  // A tour through the four rooms; the robot turns on the spot and moves between waypoints.
  const std::vector<Point2> waypoints = {
      {1.0, 1.0},  {2.0, 3.0},  {4.5, 3.0},  {5.0, 1.95}, {7.0, 1.95}, {10.5, 1.0}, {10.5, 3.0},
      {8.95, 3.5}, {8.95, 5.0}, {11.0, 5.5}, {11.0, 7.0}, {8.0, 7.0},  {7.0, 5.95}, {5.0, 5.95},
      {3.0, 5.0},  {2.45, 4.6}, {2.45, 3.5}, {2.45, 4.6}, {1.0, 5.5}};
  Pose2 pose{1.0, 1.0, 0.0};
  // Initial spin so the robot stands in known free space.
  for (int k = 0; k < 8; ++k) {
    pose.yaw = k * kPi / 4.0;
    scan(map, world, pose, 60.0 * kPi / 180.0, 4.0, 40);
  }
  const CellIndex robot0 = map.cell_at(pose.position());
  REQUIRE(incremental.detect(map, robot0) == FrontierStatus::ok);
  Random rng(5);
  int updates = 0, fallbacks = 0, kept_total = 0, left_locally = 0;
  for (std::size_t w = 1; w < waypoints.size(); ++w) {
    const Point2 from = waypoints[w - 1], to = waypoints[w];
    const double heading = std::atan2(to.y - from.y, to.x - from.x);
    const int steps = static_cast<int>(distance(from, to) / 0.25) + 1;
    for (int s = 1; s <= steps; ++s) {
      const double t = static_cast<double>(s) / steps;
      pose = {from.x + t * (to.x - from.x), from.y + t * (to.y - from.y),
              heading + 0.6 * std::sin(0.7 * (updates + s))};
      CellBox changed = scan(map, world, pose, 60.0 * kPi / 180.0, 4.0, 40);
      // Now and then a free cell turns occupied (sensor noise): R may split.
      if (rng.bernoulli(0.1)) {
        const CellIndex c{static_cast<int>(rng.below(240)), static_cast<int>(rng.below(160))};
        if (map.state(c) == CellState::free && distance(map.center_of(c), pose.position()) > 0.5) {
          map.set_log_odds(c, 2.0f);
          changed.include(c);
        }
      }
      const CellIndex robot = map.cell_at(pose.position());
      const FrontierStatus si = incremental.update(map, robot, changed);
      const FrontierStatus sf = full.detect(map, robot);
      REQUIRE(si == sf);
      REQUIRE(si == FrontierStatus::ok);
      REQUIRE(test::frontier_groups(incremental, map) == test::frontier_groups(full, map));
      // Frontier by frontier against the full detection (the oracle), matched by identity
      // (min_cell_index): the incremental list keeps carried-over frontiers in their old places.
      REQUIRE(by_identity(incremental) == by_identity(full));
      ++updates;
      if (incremental.stats().full_detection) ++fallbacks;
      if (incremental.stats().left_region > 0) ++left_locally;
      kept_total += static_cast<int>(incremental.stats().kept_frontiers);
    }
  }
  INFO("updates " << updates << " fallbacks " << fallbacks << " kept " << kept_total
                  << " left locally " << left_locally);
  CHECK(updates > 100);
  CHECK(left_locally > 0);         // the noise path ran: cells left R without a full detection
  CHECK(fallbacks < updates / 2);  // most updates were incremental
  CHECK(kept_total > updates);     // frontiers were carried over
  CHECK(full.frontier_count() > 0);
}

TEST_CASE("incremental frontier detection equals full detection under random rectangle reveals") {
  Random rng(77);
  const int w = 80, h = 60;
  FrontierOptions o;
  o.min_frontier_size_m = 0.15;  // 3 cells
  o.max_frontiers = 500;
  o.max_frontier_cells = 5000;
  for (int run = 0; run < 8; ++run) {
    OccupancyGrid map = test::unknown_grid(w, h);
    FrontierDetector incremental, full;
    REQUIRE(incremental.reserve(o, w, h));
    REQUIRE(full.reserve(o, w, h));
    const CellIndex robot{40, 30};
    for (int y = 28; y <= 32; ++y)
      for (int x = 38; x <= 42; ++x) map.set_log_odds({x, y}, -2.0f);
    REQUIRE(incremental.detect(map, robot) == FrontierStatus::ok);
    for (int step = 0; step < 60; ++step) {
      const int x0 = static_cast<int>(rng.below(w)), y0 = static_cast<int>(rng.below(h));
      const int x1 = std::min(w - 1, x0 + static_cast<int>(rng.below(15)));
      const int y1 = std::min(h - 1, y0 + static_cast<int>(rng.below(15)));
      const double p_free = rng.uniform(0.5, 1.0);
      const bool allow_unknown = rng.bernoulli(0.2);
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          if (CellIndex{x, y} == robot) continue;
          const double u = rng.uniform();
          const float v = u < p_free ? -2.0f : (allow_unknown && u < p_free + 0.1) ? 0.0f : 2.0f;
          map.set_log_odds({x, y}, v);
        }
      // The caller may pass a bigger box than needed.
      CellBox changed{x0 - static_cast<int>(rng.below(3)), y0, x1,
                      y1 + static_cast<int>(rng.below(3))};
      REQUIRE(incremental.update(map, robot, changed) == full.detect(map, robot));
      REQUIRE(test::frontier_groups(incremental, map) == test::frontier_groups(full, map));
      REQUIRE(by_identity(incremental) == by_identity(full));
    }
  }
}

TEST_CASE("incremental update with an empty box keeps the frontiers") {
  OccupancyGrid map = test::unknown_grid(20, 20);
  for (int y = 5; y <= 15; ++y)
    for (int x = 5; x <= 15; ++x) map.set_log_odds({x, y}, -2.0f);
  FrontierDetector d;
  REQUIRE(d.reserve(FrontierOptions{}, 20, 20));
  REQUIRE(d.detect(map, {10, 10}) == FrontierStatus::ok);
  const test::FrontierGroups before = test::frontier_groups(d, map);
  REQUIRE(before.size() == 1);  // the square's ring of 44 cells... 8-connected through corners
  CHECK(before[0].size() == 44);
  REQUIRE(d.update(map, {10, 10}, CellBox{}) == FrontierStatus::ok);
  CHECK_FALSE(d.stats().full_detection);
  CHECK(test::frontier_groups(d, map) == before);
}

TEST_CASE("incremental update after a capacity outcome falls back to a full detection") {
  OccupancyGrid map = test::unknown_grid(40, 40);
  for (int y = 15; y <= 25; ++y)
    for (int x = 15; x <= 25; ++x) map.set_log_odds({x, y}, -2.0f);
  FrontierOptions o;
  o.max_frontier_cells = 50;  // the 11 x 11 square has a 44-cell ring of frontier cells
  FrontierDetector d, reference;
  REQUIRE(d.reserve(o, 40, 40));
  REQUIRE(reference.reserve(o, 40, 40));
  REQUIRE(d.detect(map, {20, 20}) == FrontierStatus::ok);
  // Grow the square to 15 x 15: a 60-cell ring does not fit.
  for (int y = 13; y <= 27; ++y)
    for (int x = 13; x <= 27; ++x) map.set_log_odds({x, y}, -2.0f);
  CHECK(d.update(map, {20, 20}, CellBox{13, 13, 27, 27}) == FrontierStatus::cell_capacity);
  // Shrink the known area again (cells back to unknown): the next update must start afresh.
  for (int y = 13; y <= 27; ++y)
    for (int x = 13; x <= 27; ++x)
      if (x < 15 || x > 25 || y < 15 || y > 25) map.set_log_odds({x, y}, 0.0f);
  REQUIRE(d.update(map, {20, 20}, CellBox{13, 13, 27, 27}) == FrontierStatus::ok);
  CHECK(d.stats().full_detection);
  REQUIRE(reference.detect(map, {20, 20}) == FrontierStatus::ok);
  CHECK(test::frontier_groups(d, map) == test::frontier_groups(reference, map));
}

namespace {
std::vector<bool> region_of(const FrontierDetector& d, const OccupancyGrid& g) {
  std::vector<bool> out(g.cell_count());
  for (std::size_t i = 0; i < g.cell_count(); ++i)
    out[i] = d.reachable({static_cast<int>(i % static_cast<std::size_t>(g.width())),
                          static_cast<int>(i / static_cast<std::size_t>(g.width()))});
  return out;
}
}  // namespace

TEST_CASE("cells that leave R are taken out in place while R holds together, else R is searched") {
  // Two rooms joined by a two-cell door at x = 10; the right room's far end is unknown.
  const std::vector<std::string> rows = {
      "####################",   //
      "#.........#......??#",   //
      "#.........#......??#",   //
      "#.........#......??#",   //
      "#.................??#",  //
      "#.................??#",  //
      "#.........#......??#",   //
      "#.........#......??#",   //
      "####################",
  };
  OccupancyGrid map = test::grid_from(rows, 0.05);
  FrontierOptions o;
  o.min_frontier_size_m = 0.1;
  FrontierDetector incremental, full;
  REQUIRE(incremental.reserve(o, map.width(), map.height()));
  REQUIRE(full.reserve(o, map.width(), map.height()));
  const CellIndex robot{3, 4};
  REQUIRE(incremental.detect(map, robot) == FrontierStatus::ok);
  REQUIRE(incremental.frontier_count() == 1);  // the unknown band, 7 rows tall
  CHECK(incremental.reachable({15, 2}));

  // A speck of noise in the left room: R holds together round it.
  map.set_log_odds({5, 2}, 2.0f);
  REQUIRE(incremental.update(map, robot, CellBox{5, 2, 5, 2}) == FrontierStatus::ok);
  CHECK_FALSE(incremental.stats().full_detection);
  CHECK(incremental.stats().left_region == 1);
  CHECK_FALSE(incremental.reachable({5, 2}));
  REQUIRE(full.detect(map, robot) == FrontierStatus::ok);
  CHECK(test::frontier_groups(incremental, map) == test::frontier_groups(full, map));
  CHECK(region_of(incremental, map) == region_of(full, map));

  // The door closes: the right room, and with it the frontier, is cut off.
  map.set_log_odds({10, 4}, 2.0f);
  map.set_log_odds({10, 5}, 2.0f);
  REQUIRE(incremental.update(map, robot, CellBox{10, 4, 10, 5}) == FrontierStatus::ok);
  CHECK(incremental.stats().full_detection);
  CHECK(incremental.stats().reason == FullDetectionReason::region_split);
  CHECK_FALSE(incremental.reachable({15, 2}));
  CHECK(incremental.frontier_count() == 0);
  REQUIRE(full.detect(map, robot) == FrontierStatus::ok);
  CHECK(test::frontier_groups(incremental, map) == test::frontier_groups(full, map));
  CHECK(region_of(incremental, map) == region_of(full, map));

  // One door cell opens again, then the half of R beside the robot's wall turns unknown: the door
  // is a one-cell neck, and R still holds together through it.
  map.set_log_odds({10, 5}, -2.0f);
  REQUIRE(incremental.update(map, robot, CellBox{10, 5, 10, 5}) == FrontierStatus::ok);
  CHECK(incremental.reachable({15, 2}));
  map.set_log_odds({12, 6}, 0.0f);
  map.set_log_odds({12, 7}, 0.0f);
  REQUIRE(incremental.update(map, robot, CellBox{12, 6, 12, 7}) == FrontierStatus::ok);
  CHECK_FALSE(incremental.stats().full_detection);
  CHECK(incremental.stats().left_region == 2);
  REQUIRE(full.detect(map, robot) == FrontierStatus::ok);
  CHECK(test::frontier_groups(incremental, map) == test::frontier_groups(full, map));
  CHECK(region_of(incremental, map) == region_of(full, map));
}

TEST_CASE("incremental detection equals full detection under random edits of every kind") {
  // Boxes of cells set free, occupied or unknown at random, on random rooms: R grows, shrinks and
  // splits. After every edit the incremental result must be the full detection's, frontier for
  // frontier and cell for cell of R.
  int left_locally = 0, splits = 0, incremental_updates = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    Random rng(seed);
    const int w = 40 + static_cast<int>(rng.below(40)), h = 30 + static_cast<int>(rng.below(30));
    OccupancyGrid map = test::unknown_grid(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const bool border = x == 0 || y == 0 || x == w - 1 || y == h - 1;
        map.set_log_odds({x, y}, border ? 2.0f : x < w / 2 ? -2.0f : 0.0f);
      }
    for (int k = 0; k < 6; ++k) {  // interior walls with gaps
      const int x = 2 + static_cast<int>(rng.below(static_cast<std::uint64_t>(w - 4)));
      for (int y = 1; y < h - 1; ++y)
        if (rng.bernoulli(0.8)) map.set_log_odds({x, y}, 2.0f);
    }
    FrontierOptions o;
    o.min_frontier_size_m = 0.1;
    o.max_frontiers = 500;
    o.max_frontier_cells = 20000;
    o.split_check_margin_m = 0.05 * static_cast<double>(1 + rng.below(12));
    FrontierDetector incremental, full;
    REQUIRE(incremental.reserve(o, w, h));
    REQUIRE(full.reserve(o, w, h));
    const CellIndex robot{w / 4, h / 2};
    map.set_log_odds(robot, -2.0f);
    REQUIRE(incremental.detect(map, robot) == full.detect(map, robot));
    for (int edit = 0; edit < 30; ++edit) {
      const int x0 = 1 + static_cast<int>(rng.below(static_cast<std::uint64_t>(w - 2)));
      const int y0 = 1 + static_cast<int>(rng.below(static_cast<std::uint64_t>(h - 2)));
      const int x1 = std::min(w - 2, x0 + static_cast<int>(rng.below(6)));
      const int y1 = std::min(h - 2, y0 + static_cast<int>(rng.below(6)));
      const std::uint64_t kind = rng.below(3);
      const float value = kind == 0 ? -2.0f : kind == 1 ? 2.0f : 0.0f;
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x)
          if (!(CellIndex{x, y} == robot)) map.set_log_odds({x, y}, value);
      INFO("seed " << seed << " edit " << edit);
      const FrontierStatus si = incremental.update(map, robot, CellBox{x0, y0, x1, y1});
      const FrontierStatus sf = full.detect(map, robot);
      REQUIRE(si == sf);
      REQUIRE(test::frontier_groups(incremental, map) == test::frontier_groups(full, map));
      REQUIRE(region_of(incremental, map) == region_of(full, map));
      if (!incremental.stats().full_detection) ++incremental_updates;
      if (incremental.stats().left_region > 0) ++left_locally;
      if (incremental.stats().reason == FullDetectionReason::region_split) ++splits;
    }
  }
  INFO("incremental " << incremental_updates << " left locally " << left_locally << " splits "
                      << splits);
  CHECK(incremental_updates > 600);  // of 1200
  CHECK(left_locally > 100);
  CHECK(splits > 10);
}
