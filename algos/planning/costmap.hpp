#pragma once
// Navigation costmap derived from an OccupancyGrid: occupied cells inflated by the robot footprint
// plus a safety margin become lethal, a linear cost gradient surrounds them, and unknown cells are
// either traversable at a penalty or forbidden. Built by an exact Euclidean distance transform
// (Felzenszwalb & Huttenlocher 2012) in O(cells) work with integer squared distances, so the same
// map gives the same costs bit for bit on every platform.
//
// Cost encoding (one byte per cell): 0 = free of penalty, 1..kMaxPenalty = a penalty p that makes a
// step into the cell cost (1 + p / kPenaltyScale) times its length, kLethal = not traversable.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct CostmapOptions {
  double footprint_radius_m = 0.17;   // robot disc radius
  double inflation_margin_m = 0.05;   // extra clearance; lethal radius = footprint + margin
  double gradient_distance_m = 0.25;  // beyond the lethal radius the penalty decays to 0 over this
  double gradient_max_factor = 1.0;   // extra cost factor just outside the lethal radius (1 = x2)
  bool unknown_traversable = true;    // false: unknown cells are lethal
  double unknown_factor = 1.0;        // extra cost factor of an unknown cell (1 = twice the cost)

  Status validate() const;
};

class Costmap : public GridGeometry {
 public:
  static constexpr std::uint8_t kLethal = 255;
  static constexpr std::uint8_t kMaxPenalty = 254;
  // A penalty p multiplies a step's cost by (kPenaltyScale + p) / kPenaltyScale.
  static constexpr std::uint32_t kPenaltyScale = 64;
  // Squared distances (cells^2) are stored in 16 bits: the band of footprint + margin + gradient
  // may span at most 255 cells (12.7 m at 5 cm), which reserve() checks.
  static constexpr std::int64_t kMaxSquaredDistance = 255 * 255;

  enum class BuildResult : std::uint8_t { built, not_reserved, size_mismatch };

  Costmap() = default;

  // Memory for a grid of width x height cells (costs, squared-distance scratch, row buffers).
  static std::size_t bytes_required(const CostmapOptions& options, int width_cells,
                                    int height_cells, double resolution_m);
  // Start-up: validates the options and reserves every buffer for grids of this geometry.
  Status reserve(const CostmapOptions& options, int width_cells, int height_cells,
                 double resolution_m);
  // Same, taking the geometry from the grid the costmap will be built from.
  Status reserve(const CostmapOptions& options, const OccupancyGrid& grid);
  // Rebuilds all costs from the grid into the reserved storage (no allocation). O(cells).
  // The grid must have the reserved width, height and resolution (else size_mismatch).
  BuildResult build(const OccupancyGrid& grid);
  // Recomputes only the costs the cells of `changed` can affect (the box grown by the distance
  // band), exactly as build() would: O(area of the grown box), so a scan update costs a few
  // thousand cells instead of the whole grid. `changed` must contain every cell whose state
  // changed since the last build()/update(); the first call after reserve() builds everything.
  BuildResult update(const OccupancyGrid& grid, const CellBox& changed);
  // update() spread over calls, so that a tick does a bounded slice: begin_update() takes the box
  // (the whole grid before the first build), then step_update() processes whole rows until at
  // least `max_cells` cells are done and returns true once the costs are current. Costs must not
  // be read in between. A grid that changes between steps is fine when those changes are given
  // to a later update, which recomputes every cost they can reach.
  BuildResult begin_update(const OccupancyGrid& grid, const CellBox& changed);
  bool step_update(const OccupancyGrid& grid, std::size_t max_cells, std::uint64_t& work_units);
  bool updating() const { return stage_ != UpdateStage::idle; }

  const CostmapOptions& options() const { return options_; }
  bool built() const { return built_; }
  // Forgets the costs: the next update() or begin_update() rebuilds every cell (a rebuild left
  // half done, e.g. by a plan that was dropped, must not be taken for current costs).
  void invalidate() {
    built_ = false;
    stage_ = UpdateStage::idle;
  }
  std::size_t cell_count() const { return cost_.size(); }

  std::uint8_t cost(CellIndex c) const { return cost_[index(c)]; }
  std::uint8_t cost_at(std::size_t i) const { return cost_[i]; }
  // Outside the map reads as lethal: plans never leave the grid.
  bool lethal(CellIndex c) const { return !contains(c) || cost_[index(c)] == kLethal; }
  // Distance from the cell centre to the nearest occupied cell centre, saturated at the edge of
  // the gradient band (lethal radius + gradient distance).
  double obstacle_distance_m(CellIndex c) const;
  // Lethal radius in metres (footprint + margin).
  double lethal_radius_m() const {
    return options_.footprint_radius_m + options_.inflation_margin_m;
  }

  const std::vector<std::uint8_t>& costs() const { return cost_; }
  // Recovery: a smaller inflation margin (0 = the bare footprint), at most the one reserved with.
  // The costs are stale until the next build()/update(), which then rebuilds every cell. False
  // (nothing changed) for a margin outside [0, reserved margin].
  bool set_inflation_margin_m(double margin_m);

 private:
  CostmapOptions options_;
  bool built_ = false;
  void compute_penalties();
  enum class UpdateStage : std::uint8_t { idle, columns_down, columns_up, rows };
  UpdateStage stage_ = UpdateStage::idle;
  CellBox update_r_;   // cells whose costs the staged update recomputes
  CellBox update_in_;  // cells whose obstacles can reach them
  int next_row_ = 0;
  double reserved_margin_m_ = 0.0;
  std::int64_t saturation_squared_cells_ = 0;  // squared distances are clamped here
  std::vector<std::uint8_t> cost_;
  std::vector<std::uint16_t> squared_distance_;            // cells^2, clamped at saturation
  std::vector<std::uint8_t> penalty_by_squared_distance_;  // lookup, index = squared cells
  std::vector<std::int64_t> line_values_;                  // 1-D transform scratch
  std::vector<std::int32_t> envelope_vertex_;
  std::vector<double> envelope_boundary_;
  std::vector<std::int64_t> line_output_;
  std::vector<std::uint16_t> column_distance_;  // update(): column pass scratch (cells), per cell
};

}  // namespace sae::algos
