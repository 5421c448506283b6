#pragma once
// The world snapshot: what perception knows, copied at a fixed rate (default 2 Hz) into storage
// reserved at start-up. Planners read only snapshots, so a planner's view cannot change under it
// within a tick and every planner sees the same world (the paper's system design).
#include <cstddef>
#include <cstdint>
#include <limits>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/perception/view_score.hpp"
#include "hal/clock.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/pose2.hpp"

namespace sae::fsm {

struct SnapshotKeyframe {
  std::uint32_t id = 0;
  Pose2 pose;  // map frame, current estimate
  // Number of features detected in the keyframe's image (the paper's view score); -1 when it
  // has none (no image, no camera), kViewScorePending while the visual pipeline still works on it
  // (a few ticks after the keyframe).
  std::int32_t view_score = -1;
};
constexpr std::int32_t kViewScorePending =
    algos::kViewScorePending;  // algos/perception/view_score.hpp

struct WorldSnapshot {
  std::uint64_t sequence = 0;  // 0: no snapshot taken yet
  hal::TimeNs stamp_ns = 0;
  Pose2 robot_pose;           // map frame, at the snapshot time
  algos::OccupancyGrid grid;  // same geometry as the live grid
  // Cells changed since the previous snapshot (the whole grid after a map rebuild), so planners
  // can update incrementally; a planner that skips snapshots accumulates these boxes.
  algos::CellBox changed;
  FixedVector<SnapshotKeyframe> keyframes;
  std::uint64_t loop_closures = 0;
  // Uncertainty of the latest keyframe relative to the keyframe the mission named with
  // MotionPort::set_uncertainty_reference() (e.g. the nearest lighthouse): the trace of the
  // relative position covariance, m^2. NaN while unknown (no reference, or no SLAM back-end).
  double relative_position_variance_m2 = std::numeric_limits<double>::quiet_NaN();
  std::uint32_t uncertainty_reference_id = 0;

  static std::size_t bytes_required(std::size_t grid_cells, std::size_t keyframe_capacity) {
    return grid_cells * sizeof(float) + keyframe_capacity * sizeof(SnapshotKeyframe);
  }
};

}  // namespace sae::fsm
