#pragma once
// The room the mission tests drive in: 6 m x 6 m at 0.05 m (120 x 120 cells, origin (-3, -3)),
// occupied walls on the border and free inside, the columns from `unknown_from_column` to the
// east wall unknown (the frontier band of the SAE scripts; 119 leaves none). Both grids are
// reserved here; the snapshot's whole grid is marked changed.
#include "algos/mapping/occupancy_grid.hpp"
#include "fsm/planners/world_snapshot.hpp"

namespace sae::test {

constexpr int kRoomCells = 120;
constexpr int kRoomNoUnknown = kRoomCells - 1;

// False when a grid cannot be reserved.
inline bool build_room(algos::OccupancyGrid& geometry, fsm::WorldSnapshot& snap,
                       int unknown_from_column = kRoomNoUnknown) {
  algos::OccupancyOptions go;
  go.resolution_m = 0.05;
  if (!geometry.reserve(go, kRoomCells, kRoomCells, Point2{-3.0, -3.0})) return false;
  if (!snap.grid.reserve(go, kRoomCells, kRoomCells, Point2{-3.0, -3.0})) return false;
  const int last = kRoomCells - 1;
  for (int y = 0; y < kRoomCells; ++y)
    for (int x = 0; x < kRoomCells; ++x) {
      const bool wall = x == 0 || y == 0 || x == last || y == last;
      snap.grid.set_log_odds({x, y}, wall ? 2.0f : x >= unknown_from_column ? 0.0f : -2.0f);
    }
  snap.changed = algos::CellBox{0, 0, last, last};
  return true;
}

}  // namespace sae::test
