#include <catch2/catch.hpp>
#include <cmath>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/mapping/scan.hpp"
#include "tests/refusal_check.hpp"
#include "tests/test_planning_grids.hpp"

using namespace sae;
using namespace sae::algos;

TEST_CASE("grid geometry: start pose at the centre, cell lookups by hand") {
  const OccupancyGrid g = test::centred_grid(0.5, 4.0, 2.0);
  REQUIRE(g.width() == 8);
  REQUIRE(g.height() == 4);
  CHECK(g.origin().x == Approx(-2.0));
  CHECK(g.origin().y == Approx(-1.0));
  CHECK(g.cell_at({0.0, 0.0}) == CellIndex{4, 2});
  CHECK(g.cell_at({-0.01, -0.01}) == CellIndex{3, 1});
  CHECK(g.center_of({0, 0}).x == Approx(-1.75));
  CHECK(g.center_of({0, 0}).y == Approx(-0.75));
  CHECK(g.state({0, 0}) == CellState::unknown);
  CHECK(OccupancyGrid::bytes_required(g.options()) == 32 * sizeof(float));
}

TEST_CASE("log-odds updates clamp and classify through the thresholds") {
  OccupancyOptions o;
  o.width_m = 1.0;
  o.height_m = 1.0;
  OccupancyGrid g;
  REQUIRE(g.reserve(o));
  const std::size_t i = g.index({3, 3});
  g.add_log_odds(i, -0.4f);
  CHECK(g.state_at(i) == CellState::free);
  g.add_log_odds(i, 0.85f);  // -0.4 + 0.85 = 0.45 > 0.3
  CHECK(g.state_at(i) == CellState::occupied);
  for (int k = 0; k < 20; ++k) g.add_log_odds(i, 0.85f);
  CHECK(g.log_odds_at(i) == Approx(4.0));
  g.add_log_odds(i, -4.0f);  // back to 0: never-observed value reads unknown
  CHECK(g.state_at(i) == CellState::unknown);
}

TEST_CASE("options validation names the field, value and range") {
  OccupancyOptions o;
  o.resolution_m = -1.0;
  o.width_m = 1e6;
  test::check_refusal_names(o.validate(), {"resolution_m = -1 m", "width_m = 1e+06 m"});
  OccupancyGrid g;
  CHECK_FALSE(g.reserve(o));
}

TEST_CASE("a scan straight ahead frees the cells before the wall and marks the wall") {
  OccupancyGrid g = test::centred_grid(0.1, 4.0, 4.0);

  hal::DepthSensorInfo info;
  info.intrinsics = {3, 1, 1.0, 1.0, 1.5, 0.0};  // three columns, bearings atan(1), 0, -atan(1)
  info.min_range_m = 0.1;
  info.max_range_m = 3.0;
  ScanGeometry geometry;
  REQUIRE(geometry.configure(info, test::one_row_scan(info)));  // no-return beams: tested below
  REQUIRE(geometry.beam_count() == 3);
  CHECK(geometry.bearing_rad(0) == Approx(std::atan(1.0)));
  CHECK(geometry.bearing_rad(1) == Approx(0.0));
  CHECK(geometry.bearing_rad(2) == Approx(-std::atan(1.0)));

  hal::DepthFrame frame;
  frame.allocate(info.intrinsics);
  frame.depth_m = {0.0f, 1.0f, 0.0f};  // only the centre column sees a wall 1 m ahead
  ScanExtractor extractor;
  REQUIRE(extractor.reserve(geometry));
  float ranges[3];
  REQUIRE(extractor.extract(geometry, frame, ranges) == 1);
  CHECK(ranges[1] == Approx(1.0f));

  // Robot at (0.05, 0.05), the centre of cell (20, 20), looking along +x.
  const std::size_t updated = integrate_scan(g, geometry, Pose2{0.05, 0.05, 0.0}, ranges);
  // Hit at x = 1.05 -> cell floor(30.5) = 30; cells 20..29 are misses (10) plus one hit.
  CHECK(updated == 11);
  for (int x = 20; x <= 29; ++x) CHECK(g.state({x, 20}) == CellState::free);
  CHECK(g.state({30, 20}) == CellState::occupied);
  CHECK(g.state({31, 20}) == CellState::unknown);
  CHECK(g.state({25, 21}) == CellState::unknown);
}

namespace {
// A 10 m x 10 m grid at 0.1 m and nine beams over a narrow fan (fx large: every bearing within
// 0.5 degrees of the axis), no-return clearing 2.5 m bounded by 3 neighbours each side.
struct NarrowFan {
  OccupancyGrid g = test::centred_grid(0.1, 10.0, 10.0);
  hal::DepthSensorInfo info;
  ScanOptions so;
  ScanGeometry geometry;
  explicit NarrowFan(double min_range_m) {
    info.intrinsics = {9, 1, 1000.0, 1000.0, 4.5, 0.0};
    info.min_range_m = min_range_m;
    info.max_range_m = 4.0;
    so.band_rows = 1;
    so.no_return_free_m = 2.5;
    so.no_return_neighbours = 3;
    REQUIRE(geometry.configure(info, so));
  }
};
}  // namespace

TEST_CASE("a beam without a return clears only up to where its neighbours see an obstacle") {
  NarrowFan fan(0.1);
  OccupancyGrid& g = fan.g;
  ScanOptions& so = fan.so;
  ScanGeometry& geometry = fan.geometry;
  const hal::DepthSensorInfo& info = fan.info;
  // All nine without a return: open space, cleared 2.5 m ahead (cells 50..74 from x = 0.05).
  float open[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  integrate_scan(g, geometry, Pose2{0.05, 0.05, 0.0}, open);
  CHECK(g.state(g.cell_at({2.45, 0.05})) == CellState::free);
  CHECK(g.state(g.cell_at({2.65, 0.05})) == CellState::unknown);
  // One beam sees a wall 1.5 m ahead and every beam is its neighbour (window 8): the others clear
  // up to one cell short of 1.5 m, so the wall cell keeps only its hit.
  so.no_return_neighbours = 8;
  REQUIRE(geometry.configure(info, so));
  g.clear();
  float wall[9] = {0, 0, 0, 1.5f, 0, 0, 0, 0, 0};
  integrate_scan(g, geometry, Pose2{0.05, 0.05, 0.0}, wall);
  CHECK(g.state(g.cell_at({1.25, 0.05})) == CellState::free);
  CHECK(g.state(g.cell_at({1.55, 0.05})) == CellState::occupied);
  CHECK(g.state(g.cell_at({1.75, 0.05})) == CellState::unknown);
  // Clearing switched off: no-return beams leave the map alone.
  so.no_return_free_m = 0.0;
  REQUIRE(geometry.configure(info, so));
  g.clear();
  integrate_scan(g, geometry, Pose2{0.05, 0.05, 0.0}, open);
  CHECK(g.state(g.cell_at({1.05, 0.05})) == CellState::unknown);
}

TEST_CASE("a beam without a return never erases an obstacle the map holds (too near to range)") {
  NarrowFan fan(0.2);
  OccupancyGrid& g = fan.g;
  const ScanGeometry& geometry = fan.geometry;
  // Seen from 1 m away, a pillar face at x = 1.05 m (cell 10) is mapped as occupied.
  float far_view[9] = {1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f};
  integrate_scan(g, geometry, Pose2{0.05, 0.05, 0.0}, far_view);
  REQUIRE(g.state(g.cell_at({1.05, 0.05})) == CellState::occupied);
  // Right up against it, nearer than the 0.2 m minimum range, every beam reads zero. Many such
  // scans must leave the face occupied and the cells behind it unknown, while the free space in
  // front of it (x = 0.95 m) stays free.
  float too_near[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  for (int i = 0; i < 20; ++i) integrate_scan(g, geometry, Pose2{0.90, 0.05, 0.0}, too_near);
  CHECK(g.state(g.cell_at({1.05, 0.05})) == CellState::occupied);
  CHECK(g.state(g.cell_at({1.55, 0.05})) == CellState::unknown);
  CHECK(g.state(g.cell_at({0.95, 0.05})) == CellState::free);
  // A real return beyond the face is direct evidence and may still clear it (a moved obstacle).
  float through[9] = {2.0f, 2.0f, 2.0f, 2.0f, 2.0f, 2.0f, 2.0f, 2.0f, 2.0f};
  for (int i = 0; i < 20; ++i) integrate_scan(g, geometry, Pose2{0.05, 0.05, 0.0}, through);
  CHECK(g.state(g.cell_at({1.05, 0.05})) == CellState::free);
}

TEST_CASE("cell_at saturates far outside the grid instead of overflowing an int") {
  sae::algos::OccupancyOptions o;
  o.resolution_m = 0.05;
  sae::algos::OccupancyGrid grid;
  REQUIRE(grid.reserve(o, 10, 10, sae::Point2{0.0, 0.0}));
  // 2^30 cells: the saturation bound (cell_coordinate), worked out from the header's rule.
  const int limit = 1 << 30;
  const sae::algos::CellIndex far = grid.cell_at({-3.6e299, 1e300});
  CHECK(far.x == -limit);
  CHECK(far.y == limit);
  CHECK_FALSE(grid.contains(far));
  const sae::algos::CellIndex nan = grid.cell_at({std::nan(""), 0.26});
  CHECK(nan.x == -limit);
  CHECK(nan.y == 5);
  CHECK(grid.cell_at({0.26, -0.01}).x == 5);
  CHECK(grid.cell_at({0.26, -0.01}).y == -1);
}

TEST_CASE("a depth sensor with a non-finite principal point or mount is refused") {
  // A NaN cy reached an int cast in ScanExtractor::extract (fuzz_scan_odometry).
  hal::DepthSensorInfo info;
  info.intrinsics = {3, 1, 1.0, 1.0, 1.5, 0.0};
  info.min_range_m = 0.1;
  info.max_range_m = 3.0;
  ScanGeometry geometry;
  REQUIRE(geometry.configure(info, ScanOptions{}));
  info.intrinsics.cy_px = std::nan("");
  Status s = geometry.configure(info, ScanOptions{});
  REQUIRE_FALSE(s);
  CHECK(s.message().find("fx, cx and cy must be finite") != std::string::npos);
  info.intrinsics.cy_px = 0.0;
  info.intrinsics.cx_px = HUGE_VAL;
  CHECK_FALSE(geometry.configure(info, ScanOptions{}));
  info.intrinsics.cx_px = 1.5;
  info.mount.yaw = std::nan("");
  s = geometry.configure(info, ScanOptions{});
  REQUIRE_FALSE(s);
  CHECK(s.message().find("mount pose is not finite") != std::string::npos);
}
