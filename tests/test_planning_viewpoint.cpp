#include <catch2/catch.hpp>
#include <cmath>
#include <functional>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/costmap.hpp"
#include "algos/planning/frontier_detector.hpp"
#include "algos/planning/viewpoint.hpp"
#include "tests/test_planning_grids.hpp"

using namespace sae;
using namespace sae::algos;

namespace {
// Cell painter: returns 'o' occupied, 'f' free, 'u' unknown for each cell.
OccupancyGrid paint(int w, int h, const std::function<char(int, int)>& f) {
  OccupancyOptions o;
  o.resolution_m = 0.05;
  OccupancyGrid g;
  REQUIRE(g.reserve(o, w, h, Point2{0.0, 0.0}));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const char c = f(x, y);
      g.set_log_odds({x, y}, c == 'o' ? 2.0f : c == 'f' ? -2.0f : 0.0f);
    }
  return g;
}

struct Pipeline {
  FrontierDetector detector;
  Costmap costmap;
  ViewpointGenerator generator;
  void run(const OccupancyGrid& g, CellIndex robot,
           const ViewpointOptions& vo = ViewpointOptions{}) {
    REQUIRE(detector.reserve(FrontierOptions{}, g.width(), g.height()));
    REQUIRE(test::build_costmap(costmap, g));
    REQUIRE(generator.reserve(vo, FrontierOptions{}.max_frontiers, g.resolution_m()));
    REQUIRE(detector.detect(g, robot) == FrontierStatus::ok);
    generator.generate(g, costmap, detector);
    REQUIRE(generator.viewpoints().size() == detector.frontier_count());
  }
  // The same where the grid has exactly one frontier: its viewpoint.
  const Viewpoint& run_one(const OccupancyGrid& g, CellIndex robot,
                           const ViewpointOptions& vo = ViewpointOptions{}) {
    run(g, robot, vo);
    REQUIRE(detector.frontier_count() == 1);
    return generator.viewpoints()[0];
  }
};
}  // namespace

TEST_CASE("viewpoint: open side of a room, valid pose facing the frontier") {
  // 3 m x 3 m room, walls on three sides, unknown beyond x = 3 m.
  const OccupancyGrid g = paint(120, 60, [](int x, int y) {
    if (x >= 60) return 'u';
    if (x == 0 || y == 0 || y == 59) return 'o';
    return 'f';
  });
  Pipeline p;
  p.run(g, {20, 30});
  REQUIRE(p.detector.frontier_count() == 1);
  const Frontier& f = p.detector.frontier(0);
  CHECK(f.cell_count == 58);  // x = 60, y = 1..58
  const Viewpoint& v = p.generator.viewpoints()[0];
  REQUIRE(v.status == ViewpointStatus::valid);
  CHECK(g.state(v.cell) == CellState::free);
  CHECK(p.detector.reachable(v.cell));
  CHECK_FALSE(p.costmap.lethal(v.cell));
  CHECK(p.costmap.obstacle_distance_m(v.cell) > 0.22);
  // No unknown cell within 0.22 m of the viewpoint (brute force over the whole grid).
  for (int y = 0; y < g.height(); ++y)
    for (int x = 0; x < g.width(); ++x)
      if (g.state({x, y}) == CellState::unknown)
        REQUIRE(distance(g.center_of({x, y}), v.pose.position()) > 0.22 - 1e-9);
  CHECK(v.pose.yaw == std::atan2(f.anchor.y - v.pose.y, f.anchor.x - v.pose.x));
  // A straight frontier's anchor is its middle cell: (60, 29) or (60, 30) for y = 1..58.
  CHECK(f.anchor.x == Approx(60.5 * 0.05));
  CHECK(v.distance_to_centroid_m >= 0.5 - 0.05);
  CHECK(v.distance_to_centroid_m <= 2.0 + 0.05);  // inside the preferred band
  CHECK(v.visible_samples >= 1);
  CHECK(v.evaluated_samples == 16);
  // Facing the open side: yaw within 45 degrees of +x.
  CHECK(std::fabs(v.pose.yaw) < kPi / 4.0);
  // Same inputs, same output.
  Pipeline q;
  q.run(g, {20, 30});
  CHECK(q.generator.viewpoints()[0].pose.x == v.pose.x);
  CHECK(q.generator.viewpoints()[0].pose.y == v.pose.y);
}

TEST_CASE("viewpoint: reasons when no candidate is valid") {
  SECTION("not reachable: a small known patch, every ring lands in unknown space") {
    const OccupancyGrid g = paint(100, 100, [](int x, int y) {
      return (x >= 47 && x <= 52 && y >= 47 && y <= 52) ? 'f' : 'u';
    });
    Pipeline p;
    CHECK(p.run_one(g, {50, 50}).status == ViewpointStatus::not_reachable);
  }
  SECTION("no clearance: a corridor 8 cells wide is lethal everywhere") {
    const OccupancyGrid g = paint(200, 20, [](int x, int y) {
      if (y < 5 || y > 12) return 'o';
      return x < 150 ? 'f' : 'u';
    });
    Pipeline p;
    CHECK(p.run_one(g, {20, 8}).status == ViewpointStatus::no_clearance);
  }
  SECTION("no longer out of range: the ring round an open disc, seen from its middle") {
    // Rings around the centroid (the disc's middle) would all be farther than the 1 m sensor
    // range from the ring 2.5 m away; rings around the anchor, a ring cell, reach it.
    const OccupancyGrid g = paint(140, 140, [](int x, int y) {
      const double dx = x - 70, dy = y - 70;
      return std::sqrt(dx * dx + dy * dy) <= 50.0 ? 'f' : 'u';  // 2.5 m disc
    });
    ViewpointOptions vo;
    vo.sensor_range_m = 1.0;
    vo.min_distance_m = 0.5;
    vo.max_distance_m = 1.0;
    vo.fallback_max_distance_m = 1.0;
    vo.preferred_distance_m = 0.75;
    Pipeline p;
    p.run(g, {70, 70}, vo);
    REQUIRE(p.detector.frontier_count() == 1);
    const Frontier& f = p.detector.frontier(0);
    const Point2 middle = g.center_of({70, 70});
    CHECK(distance(f.centroid, middle) < 0.1);
    CHECK(distance(f.anchor, middle) == Approx(2.5).margin(0.1));
    const Viewpoint& v = p.generator.viewpoints()[0];
    REQUIRE(v.status == ViewpointStatus::valid);
    CHECK(distance(v.pose.position(), f.anchor) <= 1.0 + 0.05);
  }
  SECTION("no line of sight: an opening hidden behind a plate") {
    const OccupancyGrid g = paint(120, 80, [](int x, int y) {
      if (x > 60) return 'u';
      if (x == 60) return (y >= 26 && y <= 34) ? 'u' : 'o';
      if (x == 0 || y == 0 || y == 79) return 'o';
      if (x >= 52 && x <= 57 && y >= 15 && y <= 45) return 'o';
      return 'f';
    });
    Pipeline p;
    p.run(g, {20, 30});
    REQUIRE(p.detector.frontier_count() == 1);
    CHECK(p.detector.frontier(0).cell_count == 9);
    CHECK(p.generator.viewpoints()[0].status == ViewpointStatus::no_line_of_sight);
  }
  SECTION("capacity: the candidate budget runs out") {
    const OccupancyGrid g = paint(100, 100, [](int x, int y) {
      return (x >= 47 && x <= 52 && y >= 47 && y <= 52) ? 'f' : 'u';
    });
    ViewpointOptions vo;
    vo.max_candidates_total = 3;
    Pipeline p;
    p.run(g, {50, 50}, vo);
    CHECK(p.generator.viewpoints()[0].status == ViewpointStatus::capacity);
    CHECK(p.generator.candidates_evaluated() == 3);
  }
}

TEST_CASE("viewpoint: fallback rings beyond the preferred band when the band has no valid pose") {
  // Wide hall (x < 106), then a corridor 8 cells wide (lethal everywhere) up to the frontier at
  // x = 150: every band candidate (<= 2 m from the centroid) lies in the corridor.
  const OccupancyGrid g = paint(200, 40, [](int x, int y) {
    if (x >= 150) return (y >= 16 && y <= 23) ? 'u' : 'o';
    if (x >= 106) return (y >= 16 && y <= 23) ? 'f' : 'o';
    return (y >= 5 && y <= 35 && x >= 1) ? 'f' : 'o';
  });
  Pipeline p;
  const Viewpoint& v = p.run_one(g, {50, 20});
  REQUIRE(v.status == ViewpointStatus::valid);
  CHECK(v.distance_to_centroid_m > 2.0);
  CHECK(v.distance_to_centroid_m <= 3.5 + 0.05);
  CHECK(v.cell.x < 106);
  CHECK(std::fabs(v.pose.yaw) < 0.2);  // looking down the corridor (+x)
  // Without fallback rings the same frontier has no clear pose.
  ViewpointOptions band_only;
  band_only.fallback_max_distance_m = band_only.max_distance_m;
  Pipeline q;
  q.run(g, {50, 20}, band_only);
  CHECK(q.generator.viewpoints()[0].status == ViewpointStatus::no_clearance);
}

TEST_CASE("viewpoint: line of sight over known free cells only") {
  const OccupancyGrid g = paint(10, 10, [](int x, int y) {
    if (x == 5 && y >= 3) return 'o';
    if (x == 7 && y == 1) return 'u';
    return 'f';
  });
  CHECK(ViewpointGenerator::line_of_sight(g, {0, 5}, {4, 5}));
  CHECK_FALSE(ViewpointGenerator::line_of_sight(g, {0, 5}, {9, 5}));  // wall at x = 5
  CHECK(ViewpointGenerator::line_of_sight(g, {0, 0}, {9, 0}));
  CHECK_FALSE(ViewpointGenerator::line_of_sight(g, {0, 1}, {9, 1}));  // unknown (7,1) blocks
  CHECK(ViewpointGenerator::line_of_sight(g, {0, 1}, {7, 1}));        // target itself unknown: ok
  CHECK(ViewpointGenerator::line_of_sight(g, {3, 3}, {3, 3}));
}

TEST_CASE("viewpoint: options validation") {
  ViewpointOptions o;
  o.max_distance_m = 5.0;  // beyond the 4 m sensor range
  o.angles_per_ring = 0;
  const Status s = o.validate();
  REQUIRE_FALSE(s);
  CHECK(s.message().find("max_distance_m") != std::string::npos);
  CHECK(s.message().find("angles_per_ring") != std::string::npos);
  CHECK(ViewpointOptions{}.validate());
}
