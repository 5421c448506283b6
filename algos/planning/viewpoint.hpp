#pragma once
// One viewpoint per frontier: a pose from which the narrow-FoV depth sensor sees the frontier.
// Candidates lie on rings around the frontier's anchor (its cell nearest the centroid: see
// Frontier::anchor), angles_per_ring directions each, radii in
// ring_step_m steps: first the preferred band min_distance_m..max_distance_m (rings ordered by
// closeness to preferred_distance_m), then, only if the band gave no valid viewpoint, the fallback
// rings beyond max_distance_m up to fallback_max_distance_m (ascending). A candidate is valid
// when it is
//   - reachable: a free cell of the robot's free region (the WFD outer BFS of FrontierDetector),
//   - clear: non-lethal in the costmap (no occupied cell within footprint + margin) and, when
//     unknown_clearance_m > 0, no unknown cell within that radius,
//   - seeing: at least one sampled frontier cell lies within sensor_range_m, inside the FoV
//     (fov_rad, centred on the yaw toward the anchor) and in line of sight (every cell strictly
//     between, on a Bresenham line, is known free).
// Score = number of visible sampled frontier cells (up to max_visibility_samples cells, spread
// evenly over the frontier). The first candidate with the highest score wins: deterministic.
#include <cstddef>
#include <cstdint>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/costmap.hpp"
#include "algos/planning/frontier_detector.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct ViewpointOptions {
  double sensor_range_m = 4.0;           // frontier cells farther than this are not seen
  double min_distance_m = 0.5;           // innermost candidate ring around the anchor
  double max_distance_m = 2.0;           // outermost ring of the preferred band
  double preferred_distance_m = 1.5;     // rings closest to this are tried first
  double fallback_max_distance_m = 3.5;  // outer rings, used when the band has no valid pose
  double ring_step_m = 0.25;
  int angles_per_ring = 16;
  double fov_rad = 60.0 * kPi / 180.0;      // full horizontal field of view
  double unknown_clearance_m = 0.22;        // 0 disables the unknown-cell clearance test
  int max_visibility_samples = 16;          // frontier cells scored per candidate
  std::size_t max_candidates_total = 4096;  // work budget per generate() call, all frontiers

  Status validate() const;
};

enum class ViewpointStatus : std::uint8_t {
  valid,
  not_reachable,     // no candidate on a free cell of the robot's region
  no_clearance,      // reachable candidates, none with clearance
  out_of_range,      // clear candidates, but no sampled frontier cell within range and FoV
  no_line_of_sight,  // in range and FoV, but every line of sight is blocked
  capacity,          // candidate budget or viewpoint capacity exhausted before this frontier
};
const char* to_string(ViewpointStatus status);

struct Viewpoint {
  std::uint16_t frontier_index = 0;
  ViewpointStatus status = ViewpointStatus::capacity;
  Pose2 pose;  // map frame; yaw faces the frontier's anchor
  CellIndex cell;
  int visible_samples = 0;
  int evaluated_samples = 0;
  double distance_to_centroid_m = 0.0;
};

class ViewpointGenerator {
 public:
  ViewpointGenerator() = default;

  static std::size_t bytes_required(const ViewpointOptions& options, std::size_t max_viewpoints,
                                    double resolution_m);
  // Start-up: precomputes the candidate pattern and the clearance disc for this resolution.
  Status reserve(const ViewpointOptions& options, std::size_t max_viewpoints, double resolution_m);

  // One viewpoint per frontier of `detector` (same order). Returns the number of valid ones.
  std::size_t generate(const OccupancyGrid& grid, const Costmap& costmap,
                       const FrontierDetector& detector);

  const FixedVector<Viewpoint>& viewpoints() const { return viewpoints_; }
  std::size_t candidates_evaluated() const { return candidates_evaluated_; }
  const ViewpointOptions& options() const { return options_; }

  // Line of sight from `from` to `to`: every cell strictly between is free. Exposed for tests.
  static bool line_of_sight(const OccupancyGrid& grid, CellIndex from, CellIndex to);

 private:
  struct Candidate {
    double dx_m = 0.0;
    double dy_m = 0.0;
    double radius_m = 0.0;
    bool fallback = false;
  };
  bool clear_of_unknown(const OccupancyGrid& grid, CellIndex c) const;
  Viewpoint evaluate(const OccupancyGrid& grid, const Costmap& costmap,
                     const FrontierDetector& detector, std::size_t frontier_index,
                     std::size_t& budget);

  ViewpointOptions options_;
  double resolution_m_ = 0.0;
  FixedVector<Candidate> pattern_;
  FixedVector<CellIndex> disc_;
  FixedVector<CellIndex> in_view_;  // frontier samples in range and field of view (scratch)
  FixedVector<Viewpoint> viewpoints_;
  std::size_t candidates_evaluated_ = 0;
};

}  // namespace sae::algos
