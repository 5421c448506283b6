#pragma once
// The motion planner's local clearance field: a square of cells centred on the robot (map-frame
// aligned), rebuilt every control tick, that answers "how far is the nearest obstacle" and "how
// far is the nearest unobserved cell" in a few lookups. Obstacle sites are live-scan endpoints
// (first, so the live view wins a cell) and occupied snapshot cells, one site per cell; a
// two-pass nearest-site sweep (Danielsson style) gives each cell its nearest site, and a 3 x 3
// query measures the exact distance to a real site. A second field holds the unknown snapshot
// cells within reach of a rollout that the live scan does not clear this tick.
//
// Fixed memory: reserve() sizes every buffer; build_*() never allocate. Deterministic: cells in
// row order, sites in the order seen.
#include <cstddef>
#include <cstdint>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/mapping/scan.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/pose2.hpp"

namespace sae::algos {

// The live scan of one tick as the field reads it: ranges in metres per beam (0 = no return),
// taken at `pose` (base, map frame). ranges_m or geometry nullptr: no scan.
struct LiveScan {
  const float* ranges_m = nullptr;
  const ScanGeometry* geometry = nullptr;
  Pose2 pose;
};

class LocalClearanceField {
 public:
  // ceil(window_m / resolution_m) cells per side.
  static std::size_t cells_per_side(double window_m, double resolution_m);
  static std::size_t bytes_required(double window_m, double resolution_m,
                                    std::size_t max_scan_beams);
  // Start-up: sizes the buffers for a window_m square at resolution_m and max_scan_beams beams.
  void reserve(double window_m, double resolution_m, std::size_t max_scan_beams);
  int cells_per_side() const { return side_; }
  // The work units one rebuild counts: the field is cleared, swept twice and filled from the
  // window of grid cells.
  std::uint64_t work_units_per_build() const;

  // Recentres the field on `pose` and fills the obstacle sites from the scan and the grid's
  // occupied cells (grid nullptr or empty: none). Keeps the scan endpoints in the base frame of
  // `pose` for the collision guard.
  void build_obstacles(const Pose2& pose, const LiveScan& scan, const OccupancyGrid* grid);
  // Fills the unobserved field (after build_obstacles, same centre): unknown cells of `grid`
  // whose square lies beyond footprint_m from `position` (the robot stands on nearer ones) and
  // within travel_m + footprint_m + one cell of it, and that `scan` does not clear.
  // enabled false (or no grid): the unobserved field is empty.
  void build_unobserved(bool enabled, Point2 position, const LiveScan& scan,
                        const OccupancyGrid* grid, double footprint_m, double travel_m);

  // Distance (m) from a map-frame point to the nearest obstacle site; window_m / 2 when none is
  // near or the point lies outside the field.
  double clearance_at(Point2 point) const;
  // Distance (m) from a map-frame point to the nearest unobserved cell (as a square); window_m / 2
  // when none is near.
  double unobserved_clearance_at(Point2 point) const;
  bool has_unobserved() const { return !unobserved_sites_.empty(); }
  // The live scan's endpoints in the base frame of the pose of the last build_obstacles().
  const FixedVector<Point2>& scan_points() const { return scan_points_; }

 private:
  bool scan_clears(const LiveScan& scan, Point2 point) const;
  // Adds `point` (map frame) to `sites` unless it lies outside the window or its cell of `field`
  // has a site already (the first one seen stays): one site per cell at most, so `sites` never
  // outgrows its capacity of one per cell.
  void add_site(Point2 point, FixedVector<std::int32_t>& field, FixedVector<Point2>& sites) const;
  void propagate_sites(FixedVector<std::int32_t>& field, const FixedVector<Point2>& sites) const;
  double nearest_site_m(const FixedVector<std::int32_t>& field, const FixedVector<Point2>& sites,
                        Point2 point, double half_cell_m) const;

  double window_m_ = 0.0;
  double resolution_m_ = 0.0;
  int side_ = 0;  // cells per side
  Point2 origin_;
  // Each cell holds the index of its nearest site (-1: none).
  FixedVector<std::int32_t> field_site_;
  FixedVector<Point2> sites_;        // map frame
  FixedVector<Point2> scan_points_;  // base frame of the current pose, for the collision guard
  // Unobserved snapshot cells (their centres) in the same layout; half their cell size.
  FixedVector<std::int32_t> unobserved_field_site_;
  FixedVector<Point2> unobserved_sites_;
  double unobserved_half_cell_m_ = 0.0;
};

}  // namespace sae::algos
