#pragma once
// A planar range scan extracted from a depth image, and its integration into the occupancy grid
// with the standard beam model: cells a beam passes through get a miss, the cell it ends in a hit.
// A beam without a return is weak evidence: a narrow-FoV depth camera reports "no return" for
// surfaces beyond its range (open space: free) and for grazing or dark surfaces (not free). Such a
// beam marks free space only up to the nearest valid return among its neighbouring beams (where an
// obstacle is known to start), and never farther than no_return_free_m; without that, a room wider
// than the sensor range could never be explored. The same zero is what the sensor reports for a
// surface nearer than its minimum range, so a no-return beam never clears a cell that already
// holds hit evidence: driving up close to a mapped pillar must not erase it.
#include <cstddef>

#include "algos/mapping/occupancy_grid.hpp"
#include "hal/depth_sensor.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/settings_registry.hpp"

namespace sae::algos {

struct ScanOptions {
  int band_rows = 5;              // rows around the principal point whose median gives each beam
  double min_range_m = 0.2;       // returns closer than this are ignored
  double max_range_m = 4.0;       // returns farther than this are ignored
  double no_return_free_m = 2.5;  // a beam without a return clears at most this far (0: never)
  int no_return_neighbours = 3;   // beams each side whose returns bound that clearing

  Status validate() const;
  // Its keys, under the scope its owner gives (hal/support/settings_registry.hpp).
  void declare_settings(SettingsScope scope);
};

// Bearings of the beams (one per image column) and the sensor's mount. Computed once at start-up.
class ScanGeometry {
 public:
  Status configure(const hal::DepthSensorInfo& sensor, const ScanOptions& options);
  std::size_t beam_count() const { return bearing_rad_.size(); }
  double bearing_rad(std::size_t beam) const { return bearing_rad_[beam]; }
  const Pose2& mount() const { return mount_; }
  const ScanOptions& options() const { return options_; }
  const hal::DepthIntrinsics& intrinsics() const { return intrinsics_; }

 private:
  FixedVector<double> bearing_rad_;
  FixedVector<double> inverse_cos_;
  Pose2 mount_;
  ScanOptions options_;
  hal::DepthIntrinsics intrinsics_;
  friend class ScanExtractor;
};

// Depth image to ranges (metres along each beam, 0 = no valid return), without allocating.
class ScanExtractor {
 public:
  Status reserve(const ScanGeometry& geometry);
  // Fills ranges_m (beam_count() values). Returns the number of valid beams.
  std::size_t extract(const ScanGeometry& geometry, const hal::DepthFrame& frame, float* ranges_m);

 private:
  FixedVector<float> column_values_;
};

// Integrates one scan taken from `base_pose` (map frame). Returns the number of cells updated (the
// work unit of mapping); beams leaving the grid are clipped at its border.
std::size_t integrate_scan(OccupancyGrid& grid, const ScanGeometry& geometry,
                           const Pose2& base_pose, const float* ranges_m);
// The most cells integrate_scan() can update for one scan of this geometry on a grid of this
// resolution (its work-unit bound): every beam walks at most the longer of max_range_m and
// no_return_free_m, one cell per step, plus the cell quantisation at both ends.
std::size_t integrate_scan_work_bound(const ScanGeometry& geometry, double resolution_m);

}  // namespace sae::algos
