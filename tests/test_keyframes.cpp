#include <catch2/catch.hpp>
#include <cmath>

#include "algos/mapping/keyframe_store.hpp"
#include "tests/test_planning_grids.hpp"

using namespace sae;
using namespace sae::algos;

TEST_CASE("keyframe policy: distance, angle and time triggers") {
  KeyframePolicyOptions o;
  o.distance_m = 0.3;
  o.angle_rad = 0.25;
  o.max_interval_s = 5.0;
  KeyframePolicy p;
  REQUIRE(p.configure(o));
  CHECK(p.due({0, 0, 0}, 0));
  p.taken({0, 0, 0}, 0);
  CHECK_FALSE(p.due({0.29, 0, 0}, hal::from_seconds(1.0)));
  CHECK(p.due({0.3, 0, 0}, hal::from_seconds(1.0)));
  CHECK_FALSE(p.due({0, 0, 0.24}, hal::from_seconds(1.0)));
  CHECK(p.due({0, 0, -0.26}, hal::from_seconds(1.0)));
  CHECK(p.due({0, 0, 0}, hal::from_seconds(5.0)));
  o.distance_m = 0.0;
  CHECK_FALSE(p.configure(o));
}

TEST_CASE("keyframe store keeps scans and refuses past its capacity") {
  KeyframeStoreOptions o;
  o.capacity = 3;
  KeyframeStore store;
  REQUIRE(store.reserve(o, 2));
  CHECK(KeyframeStore::bytes_required(o, 2) == 3 * (sizeof(Keyframe) + 2 * sizeof(float)));
  const float scan[2] = {1.5f, 0.0f};
  for (std::uint32_t i = 0; i < 3; ++i) {
    Keyframe k;
    k.id = i;
    CHECK(store.add(k, scan));
  }
  CHECK(store.full());
  CHECK_FALSE(store.add(Keyframe{}, scan));
  CHECK(store.size() == 3);
  CHECK(store.ranges(2)[0] == 1.5f);
  o.capacity = 0;
  CHECK_FALSE(store.reserve(o, 2));
}

TEST_CASE("rebuilding the grid from keyframes at corrected poses, in slices") {
  OccupancyGrid grid = test::centred_grid(0.1, 6.0, 6.0);

  hal::DepthSensorInfo info;
  info.intrinsics = {1, 1, 1.0, 1.0, 0.5, 0.0};  // one beam straight ahead
  info.min_range_m = 0.1;
  info.max_range_m = 5.0;
  ScanOptions scan_options;
  scan_options.band_rows = 1;
  ScanGeometry geometry;
  REQUIRE(geometry.configure(info, scan_options));

  KeyframeStoreOptions store_options;
  store_options.capacity = 4;
  KeyframeStore store;
  REQUIRE(store.reserve(store_options, 1));
  const float wall[1] = {2.0f};
  Keyframe a;
  a.pose = {0.05, 0.05, 0.0};  // sees a wall at x = 2.05 (cell 50)
  store.add(a, wall);
  Keyframe b;
  b.pose = {0.05, 0.05, kPi / 2};  // sees a wall at y = 2.05
  store.add(b, wall);

  GridRebuilder rebuilder;
  rebuilder.begin(grid);
  std::size_t work = 0;
  CHECK_FALSE(rebuilder.step(grid, store, geometry, 1, work));
  CHECK(grid.state(grid.cell_at({2.05, 0.05})) == CellState::occupied);
  CHECK(grid.state(grid.cell_at({0.05, 2.05})) == CellState::unknown);
  CHECK(rebuilder.step(grid, store, geometry, 1, work));
  CHECK(grid.state(grid.cell_at({0.05, 2.05})) == CellState::occupied);
  CHECK(work == 42);  // two beams of 20 misses and one hit each

  // A loop closure moves keyframe a by 0.5 m: the rebuilt map moves the wall with it.
  store[0].pose.x += 0.5;
  rebuilder.begin(grid);
  while (!rebuilder.step(grid, store, geometry, 1, work)) {
  }
  CHECK(grid.state(grid.cell_at({2.05, 0.05})) == CellState::free);
  CHECK(grid.state(grid.cell_at({2.55, 0.05})) == CellState::occupied);
}
