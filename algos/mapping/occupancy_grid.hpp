#pragma once
// Log-odds occupancy grid in the map frame (anchored at the start pose). A cell holds the log odds
// of being occupied; 0 means "never observed". Free, occupied and unknown are read only through the
// explicit thresholds of OccupancyOptions (a probabilistic map read with exact 0/100 tests finds no
// frontiers: m-explore #28, #42).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "algos/mapping/grid_geometry.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

enum class CellState : std::uint8_t { unknown = 0, free = 1, occupied = 2 };

struct OccupancyOptions {
  double resolution_m = 0.05;        // cell edge length
  double width_m = 40.0;             // extent along x; the start pose sits at the centre
  double height_m = 40.0;            // extent along y
  double log_odds_hit = 0.85;        // added to the cell a beam ends in
  double log_odds_miss = -0.40;      // added to each cell a beam passes through
  double log_odds_min = -4.0;        // clamp, keeps the map able to change its mind
  double log_odds_max = 4.0;         // clamp
  double free_threshold = -0.30;     // log odds below this: free (one clear pass suffices)
  double occupied_threshold = 0.30;  // log odds above this: occupied (one hit suffices)

  Status validate() const;
  // Its keys, under the scope its owner gives (hal/support/settings_registry.hpp).
  void declare_settings(SettingsScope scope);
};

class OccupancyGrid : public GridGeometry {
 public:
  OccupancyGrid() = default;

  // Bytes reserve() will take for these options (for the memory budget).
  static std::size_t bytes_required(const OccupancyOptions& options);
  // Start-up: sizes the grid, all cells unknown. Options must be valid.
  Status reserve(const OccupancyOptions& options);
  // Explicit geometry (tests, loaded maps): origin is the map-frame position of the outer corner
  // of cell (0, 0).
  Status reserve(const OccupancyOptions& options, int width_cells, int height_cells, Point2 origin);

  const OccupancyOptions& options() const { return options_; }
  std::size_t cell_count() const { return cells_.size(); }

  float log_odds(CellIndex c) const { return cells_[index(c)]; }
  float log_odds_at(std::size_t i) const { return cells_[i]; }
  void set_log_odds(CellIndex c, float value) { cells_[index(c)] = value; }
  CellState state(CellIndex c) const { return classify(cells_[index(c)]); }
  CellState state_at(std::size_t i) const { return classify(cells_[i]); }
  // Outside the grid reads as unknown.
  CellState state_or_unknown(CellIndex c) const {
    return contains(c) ? state(c) : CellState::unknown;
  }
  CellState classify(float log_odds) const {
    if (log_odds > occupied_threshold_) return CellState::occupied;
    if (log_odds < free_threshold_) return CellState::free;
    return CellState::unknown;
  }

  // Bayesian update of one cell (log-odds addition with clamping).
  void add_log_odds(std::size_t i, float delta) {
    float v = cells_[i] + delta;
    if (v > log_odds_max_) v = log_odds_max_;
    if (v < log_odds_min_) v = log_odds_min_;
    cells_[i] = v;
  }
  void clear();  // every cell back to unknown

  // Copies cells from a grid of identical geometry (the world snapshot). No allocation.
  void copy_cells_from(const OccupancyGrid& other);
  // Copies only the cells of `box` (inclusive bounds, clipped to the grid).
  void copy_cells_from(const OccupancyGrid& other, const CellBox& box);

  // The box of cells changed since clear_dirty() (writers mark what they touch), so that the
  // snapshot copies only what changed instead of the whole grid.
  void mark_dirty(CellIndex a, CellIndex b);
  void mark_all_dirty() { mark_dirty({0, 0}, {width_ - 1, height_ - 1}); }
  const CellBox& dirty() const { return dirty_; }
  void clear_dirty() { dirty_ = CellBox{}; }

  const std::vector<float>& cells() const { return cells_; }

 private:
  OccupancyOptions options_;
  float free_threshold_ = 0.0f;
  float occupied_threshold_ = 0.0f;
  float log_odds_min_ = 0.0f;
  float log_odds_max_ = 0.0f;
  std::vector<float> cells_;
  CellBox dirty_;
};

}  // namespace sae::algos
