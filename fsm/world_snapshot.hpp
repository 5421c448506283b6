#pragma once
// The world snapshot: what perception knows, copied at a fixed rate (default 2 Hz) into storage
// reserved at start-up. Planners read only snapshots, so a planner's view cannot change under it
// within a tick and every planner sees the same world (the paper's system design).
#include <cstddef>
#include <cstdint>

#include "algos/mapping/occupancy_grid.hpp"
#include "hal/clock.hpp"
#include "hal/core/fixed_vector.hpp"
#include "hal/core/pose2.hpp"

namespace sae::fsm {

struct SnapshotKeyframe {
  std::uint32_t id = 0;
  Pose2 pose;  // map frame, current estimate
};

struct WorldSnapshot {
  std::uint64_t sequence = 0;  // 0: no snapshot taken yet
  hal::TimeNs stamp_ns = 0;
  Pose2 robot_pose;            // map frame, at the snapshot time
  algos::OccupancyGrid grid;   // same geometry as the live grid
  FixedVector<SnapshotKeyframe> keyframes;
  std::uint64_t loop_closures = 0;

  static std::size_t bytes_required(std::size_t grid_cells, std::size_t keyframe_capacity) {
    return grid_cells * sizeof(float) + keyframe_capacity * sizeof(SnapshotKeyframe);
  }
};

}  // namespace sae::fsm
