#pragma once
// Wavefront Frontier Detection (Keidar & Kaminka 2012) with an incremental variant that
// re-searches only where the map changed (after FUEL's box update, Zhou et al. 2021).
//
// Definitions (exact, so that full and incremental detection can be compared cell by cell):
//  - R, the robot's free region: the 4-connected component of free cells containing the start
//    cell (outer BFS). 4-connectivity keeps the search from leaking through the diagonal gaps of
//    ray-cast walls. The start cell is the robot's cell if free, else the nearest free cell
//    (Euclidean, ties by row-major index) within start_search_radius_m.
//  - A frontier cell is an unknown cell with a 4-neighbour in R.
//  - A frontier is an 8-connected component of frontier cells (inner BFS), kept when its size
//    (cell count x resolution, metres) is at least min_frontier_size_m.
//  - reached_from: among the R cells 4-adjacent to the frontier, the one with the smallest outer
//    BFS distance (ties by row-major index); bfs_distance_cells is that distance.
//  - Output order: ascending (bfs_distance_cells, min_cell_index): nearest first as in WFD,
//    deterministic.
// The incremental update keeps frontiers whose cells are all more than two cells outside the
// changed box (grown by the cells newly added to R), removes the others and re-grows frontiers
// from the affected cells. BFS distances of kept cells are those of the search that produced them
// (the robot may have moved since); newly reached cells get their neighbour's distance + 1. Cells
// of R that stopped being free (depth noise beside walls, mostly) leave R when a search through R
// near them shows that the free cells beside them still connect to each other, so R cannot have
// split; otherwise, and after a capacity outcome, the update falls back to a full detection.
// A full detection can be spread over calls (begin_detect / step): a map rebuild makes the whole
// free region new, which takes milliseconds, more than a tick's slice.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct FrontierOptions {
  double min_frontier_size_m = 0.3;        // smaller frontiers are dropped (cells x resolution)
  std::size_t max_frontiers = 64;          // frontiers kept per detection
  std::size_t max_frontier_cells = 16384;  // cells over all kept frontiers
  // Cells of R (the robot's free region) a search holds: its BFS queue. 262 144 cells are 655 m2
  // of free floor at 5 cm, twice the largest home we serve (280 m2); a larger region gives
  // cell_capacity with the frontiers of the part searched.
  std::size_t max_region_cells = 262144;
  double start_search_radius_m = 0.3;  // where to look for a free start cell
  // The split check searches R within the changed box grown by this margin: a wider detour round
  // the cells that left R is not looked for, and gives a full detection.
  double split_check_margin_m = 0.5;
  // A split check whose window holds more cells goes to a full detection.
  std::size_t max_split_check_cells = 65536;
  // A changed box of more cells (a map rebuild changes the whole grid) goes to a full detection,
  // which can be sliced, where an incremental update cannot.
  std::size_t max_incremental_box_cells = 131072;

  Status validate() const;
};

// CellBox (inclusive cell rectangle) lives in algos/mapping/occupancy_grid.hpp.

struct Frontier {
  std::uint32_t first_cell = 0;  // offset into the detector's cell pool
  std::uint32_t cell_count = 0;
  Point2 centroid;  // mean of the cell centres, map frame
  // The frontier cell nearest the centroid (map frame, cell centre): where viewpoints look. The
  // centroid of a curved frontier lies off it; of the ring round an open space seen from inside,
  // near the robot, from where the ring is out of the sensor's reach.
  Point2 anchor;
  double size_m = 0.0;     // cell_count x resolution
  CellIndex reached_from;  // see the header comment
  std::uint32_t bfs_distance_cells = 0;
  std::uint32_t min_cell_index = 0;  // smallest row-major cell index: identity and sort key
  CellBox bounds;
};

enum class FrontierStatus : std::uint8_t {
  ok,
  no_free_start,      // no free cell within start_search_radius_m of the robot: nothing found
  frontier_capacity,  // max_frontiers reached: the frontiers kept so far are returned
  cell_capacity,      // max_frontier_cells or max_region_cells reached: partial result
  not_reserved,
  size_mismatch,  // grid geometry differs from the reserved one
};
const char* to_string(FrontierStatus status);

// Why a full detection ran.
enum class FullDetectionReason : std::uint8_t {
  none,            // the update was incremental
  requested,       // detect() or begin_detect() was called
  first,           // update() before any detection
  after_capacity,  // the previous result was partial (a capacity outcome)
  region_split,    // cells left R and the split check could not show R still connected
  split_window,    // cells left R within a changed box too large for the split check
  large_change,    // the changed box is larger than max_incremental_box_cells
  region_queue,    // more newly reached cells than the queue holds
  start_outside,   // the robot's start cell is not in R
};
const char* to_string(FullDetectionReason reason);

struct FrontierStats {
  std::size_t outer_cells = 0;        // cells taken into R (a sliced detection: over all its calls)
  std::size_t inner_cells = 0;        // cells visited by inner BFS (frontier growth)
  std::size_t kept_frontiers = 0;     // incremental: frontiers carried over
  std::size_t split_check_cells = 0;  // cells the split check visited
  std::size_t left_region = 0;        // incremental: cells that left R
  std::size_t cleared_cells = 0;      // full: cells whose distance was reset
  bool full_detection = false;        // this call ran (or fell back to) a full detection
  FullDetectionReason reason = FullDetectionReason::none;
};

// The detector's per-cell arrays are row-major over a grid of the occupancy grid's size, so its
// cell arithmetic is GridGeometry's (only the size is set: the detector works in cells).
class FrontierDetector : private GridGeometry {
 public:
  static constexpr std::uint16_t kNoFrontier = 0xFFFF;

  FrontierDetector() = default;

  static std::size_t bytes_required(const FrontierOptions& options, int width_cells,
                                    int height_cells);
  Status reserve(const FrontierOptions& options, int width_cells, int height_cells);

  // Full detection from scratch, in one call.
  FrontierStatus detect(const OccupancyGrid& grid, CellIndex robot_cell);
  // Incremental detection: `changed` must contain every cell whose state changed since the last
  // detection (a superset is fine). Falls back to a full detection when needed (see header).
  FrontierStatus update(const OccupancyGrid& grid, CellIndex robot_cell, CellBox changed);

  // The same, sliced. begin_detect() and begin_update() return true when `status` holds the
  // result; false when a full detection has begun: step() then advances it by about `max_work`
  // cells per call (adding the cells it did to `work_units`) and returns true once it is done.
  // The grid may change between steps (a new snapshot): the result then mixes the cell states
  // seen at each step, and the changes must reach the next update's box, as any change does.
  // While a detection runs, frontiers() is incomplete, and begin_update() returns false at once
  // without taking `changed` (the caller keeps it for the next update).
  bool begin_detect(const OccupancyGrid& grid, CellIndex robot_cell, FrontierStatus& status);
  bool begin_update(const OccupancyGrid& grid, CellIndex robot_cell, CellBox changed,
                    FrontierStatus& status);
  bool step(const OccupancyGrid& grid, std::size_t max_work, std::uint64_t& work_units,
            FrontierStatus& status);
  bool detecting() const { return phase_ != Phase::idle; }

  const FrontierOptions& options() const { return options_; }
  std::size_t frontier_count() const { return frontiers_.size(); }
  const Frontier& frontier(std::size_t i) const { return frontiers_[i]; }
  const FixedVector<Frontier>& frontiers() const { return frontiers_; }
  CellIndex frontier_cell(const Frontier& f, std::size_t k) const {
    return pool_[f.first_cell + k];
  }
  // Frontier slot holding the cell, or kNoFrontier.
  std::uint16_t frontier_of(CellIndex c) const { return label_[index(c)]; }
  // In R (the robot's free region) as of the last call.
  bool reachable(CellIndex c) const { return contains(c) && distance_[index(c)] >= 0; }
  std::int32_t bfs_distance(CellIndex c) const { return distance_[index(c)]; }
  CellIndex start_cell() const { return start_; }
  FrontierStatus last_status() const { return last_status_; }
  const FrontierStats& stats() const { return stats_; }
  using GridGeometry::height;
  using GridGeometry::width;

 private:
  bool find_start(const OccupancyGrid& grid, CellIndex robot_cell, CellIndex& start) const;
  bool is_frontier_cell(const OccupancyGrid& grid, std::size_t i) const;
  void next_generation();
  // Grows the frontier containing seed into `pool`; returns false on capacity.
  enum class GrowResult : std::uint8_t { grown, too_small, capacity };
  GrowResult grow(const OccupancyGrid& grid, std::size_t seed, FixedVector<CellIndex>& pool,
                  Frontier& out);
  FrontierStatus finish(FrontierStatus status);
  FrontierStatus check_geometry(const OccupancyGrid& grid) const;
  // Starts a full detection (see begin_detect) for the given reason.
  bool start_full(const OccupancyGrid& grid, CellIndex robot_cell, FullDetectionReason reason,
                  FrontierStatus& status);
  // True when the cells of R beside the cells that left R (in `box`) still connect through R
  // within the box grown by the margin; the search's cells are added to the stats.
  bool region_still_connected(const OccupancyGrid& grid, const CellBox& box);
  bool in_region_after(const OccupancyGrid& grid, std::size_t i) const {
    return distance_[i] >= 0 && grid.state_at(i) == CellState::free;
  }
  bool leaves_region(const OccupancyGrid& grid, std::size_t i) const {
    return distance_[i] >= 0 && grid.state_at(i) != CellState::free;
  }
  bool beside_leaving_cell(const OccupancyGrid& grid, CellIndex c) const;
  // One outer BFS step: the free 4-neighbours of queued cell i not yet in R join it at i's
  // distance + 1 (and `grown`, if given); false when the queue is full.
  bool expand_region(const OccupancyGrid& grid, std::uint32_t i, CellBox* grown);

  // A full detection in progress: reset the distances, search R, grow the frontiers.
  enum class Phase : std::uint8_t { idle, clearing, region, frontiers };
  Phase phase_ = Phase::idle;
  std::size_t phase_next_ = 0;  // next cell to clear, or next queue entry to search or seed from
  FrontierStatus region_status_ = FrontierStatus::ok;

  FrontierOptions options_;
  std::uint32_t min_cells_ = 1;
  int start_radius_cells_ = 0;
  int split_margin_cells_ = 0;
  std::vector<std::int32_t> distance_;  // outer BFS distance, -1 = not in R
  std::vector<std::uint16_t> label_;    // frontier slot per cell
  // Inner BFS generation stamp, one byte per cell: a detection or update takes a generation; after
  // 255 of them the stamps are cleared (O(cells) once every 255 calls).
  std::vector<std::uint8_t> visited_;
  std::uint8_t generation_ = 0;

 public:
  // Test seam: the generation the next call starts from, to reach the clearing of the stamps.
  void set_generation_for_testing(std::uint8_t generation) { generation_ = generation; }
  std::uint8_t generation() const { return generation_; }

 private:
  FixedVector<std::uint32_t> queue_;
  FixedVector<CellIndex> pool_;
  FixedVector<CellIndex> spare_pool_;
  FixedVector<Frontier> frontiers_;
  FixedVector<Frontier> spare_frontiers_;
  CellIndex start_;
  bool detected_ = false;
  bool needs_full_ = true;
  FrontierStatus last_status_ = FrontierStatus::not_reserved;
  FrontierStats stats_;
};

}  // namespace sae::algos
