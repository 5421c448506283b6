#pragma once
// Grid search on a Costmap: A* between two cells, or a Dijkstra distance field from one cell (to
// cost many viewpoints with a single bounded search). 8-connected; a diagonal step is allowed only
// when both orthogonal cells beside it are non-lethal (no corner cutting). Costs are integers, so
// results are exact and identical on every platform:
//   step cost = base * (Costmap::kPenaltyScale + penalty(destination cell)),
//   base = 1000 for a straight step, 1414 for a diagonal step.
// The octile heuristic kPenaltyScale * (1000 * straight + 1414 * diagonal) never exceeds the true
// remaining cost (penalties are >= 0), and is consistent, so the first expansion of a cell is
// final. Sliceable: begin*() then step(max_expansions) until it stops returning running.
//
// Start cell: the robot may stand in the inflated band, so a lethal start cell is accepted when
// AstarOptions::allow_lethal_start is set (the first step must still leave it into a non-lethal
// cell). The goal must be non-lethal.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "algos/planning/costmap.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct AstarOptions {
  // Open-list capacity in cells (a cell is in the open list at most once: a better path to an open
  // cell decreases its key in place); a full open list stops the search. The open list is the
  // search's wavefront, not its area: default-world SAE runs peak at 1 623-2 419 entries (seeds
  // 1-3, summary.json planner.open_list_peak), so 32 768 (512 KB) leaves a factor 13.
  std::size_t max_nodes = 32768;
  bool allow_lethal_start = true;  // accept a start cell inside the lethal band

  Status validate() const;
};

enum class SearchStatus : std::uint8_t {
  idle,              // no search begun
  running,           // call step() again
  found,             // A*: goal reached; distance field: every reachable cell settled
  no_path,           // A*: the open list ran empty without reaching the goal
  capacity_reached,  // max_nodes open-list entries used, or a settled cost above 2^32 - 1 units
  invalid_endpoint,  // start or goal outside the map, goal lethal, or start lethal when not allowed
};
const char* to_string(SearchStatus status);

enum class PathResult : std::uint8_t { ok, not_reached, capacity };

struct PathSummary {
  std::size_t cell_count = 0;
  double length_m = 0.0;         // geometric length through the cell centres
  std::uint64_t cost_units = 0;  // sum of step costs (see the header comment)
};

class GridPlanner {
 public:
  static constexpr std::uint32_t kStraightBase = 1000;
  static constexpr std::uint32_t kDiagonalBase = 1414;
  static constexpr std::uint64_t kNoStep = ~std::uint64_t{0};

  GridPlanner() = default;

  static std::size_t bytes_required(const AstarOptions& options, std::size_t cell_count);
  // Start-up: per-cell arrays for maps of up to `cell_count` cells and the open list.
  Status reserve(const AstarOptions& options, std::size_t cell_count);

  // The costmap must stay unchanged (not rebuilt) until the search is finished and its results
  // have been read.
  SearchStatus begin(const Costmap& costmap, CellIndex start, CellIndex goal);
  SearchStatus begin_distance_field(const Costmap& costmap, CellIndex start);
  // Expands at most max_expansions cells.
  SearchStatus step(std::size_t max_expansions);

  SearchStatus status() const { return status_; }
  std::size_t expansions() const { return expansions_; }
  std::size_t open_entries() const { return heap_.size(); }  // <= max_nodes
  // The most open entries any search since reserve() held (how much of max_nodes is used).
  std::size_t peak_open_entries() const { return peak_open_entries_; }
  std::size_t open_list_capacity() const { return options_.max_nodes; }
  CellIndex start() const { return start_; }
  CellIndex goal() const { return goal_; }

  // True when the cell's optimal cost is final in the current search.
  bool settled(CellIndex c) const;
  std::uint64_t cost_units(CellIndex c) const;  // kNoStep unless settled
  // Converts cost units to metres of clean straight travel.
  double cost_units_to_m(std::uint64_t units) const;

  // Cells from start to target inclusive.
  PathResult extract_path(CellIndex target, FixedVector<CellIndex>& cells) const;
  PathResult extract_path_points(CellIndex target, FixedVector<Point2>& points) const;
  PathSummary summarize_path(CellIndex target) const;

  // Cost of one step between neighbouring cells per the rules above; kNoStep if not allowed.
  static std::uint64_t step_cost_units(const Costmap& costmap, CellIndex from, CellIndex to);
  static std::uint64_t octile_heuristic_units(CellIndex a, CellIndex b);
  // Geometric length of a cell path (metres) and its cost recomputed step by step (kNoStep if a
  // step is not allowed).
  static double path_length_m(const FixedVector<CellIndex>& cells, double resolution_m);
  static std::uint64_t path_cost_units(const Costmap& costmap, const FixedVector<CellIndex>& cells);

 private:
  // Everything a search keeps per cell, in one 8-byte record (a neighbour visit touches one cache
  // line; 5 MB for a 640 000-cell map instead of 13):
  //  - `value`: while the cell is open, its index in heap_ (its g is the entry's f minus the
  //    heuristic, which is recomputed: no copy per cell); once closed, its g in cost units. A
  //    settled g above 2^32 - 1 stops the search with capacity_reached (a path of thousands of
  //    cells through maximum penalties; the homes we serve stay below 2^29).
  //  - `mark`: the stamp (2 * search_id_: open, 2 * search_id_ + 1: closed, else untouched)
  //    shifted left by kDirectionBits, below it the direction of the step that led into the cell
  //    (meaningless for the start cell, which is recognised by its index).
  struct Node {
    std::uint32_t value = 0;
    std::uint32_t mark = 0;
  };
  static constexpr std::uint32_t kDirectionBits = 3;
  static constexpr std::uint32_t kDirectionMask = (1u << kDirectionBits) - 1;

 public:
  // Searches between two restarts of the stamps (the stamp takes 32 - kDirectionBits bits, two
  // stamps per search). The restart rewrites every record once: O(cells), every 2^28 searches.
  static constexpr std::uint32_t kSearchesPerStampEpoch = (1u << (31 - kDirectionBits)) - 1;
  // Test seam: the number of searches begun since the last restart of the stamps, so a test can
  // reach the restart without 2^28 searches. Must be < kSearchesPerStampEpoch.
  void set_search_id_for_testing(std::uint32_t search_id) { search_id_ = search_id; }
  std::uint32_t search_id() const { return search_id_; }

 private:
  // Heap order: smaller f, then smaller h_tie, then smaller cell. `order` packs h_tie (high half)
  // and the cell (low half) so that the whole order is one 128-bit comparison (branch-free).
  struct HeapEntry {
    std::uint64_t f = 0;
    std::uint64_t order = 0;  // (h / 64, saturated) << 32 | cell
  };
  SearchStatus begin_search(const Costmap& costmap, CellIndex start, CellIndex goal, bool field);
  // The settled path to `target` walked back from it to the start, out[k] = to_output(cell k).
  template <class T, class ToOutput>
  PathResult extract(CellIndex target, FixedVector<T>& out, const ToOutput& to_output) const;
  std::uint64_t heuristic(int x, int y) const;
  // Opens the cell (or decreases its key) with cost g, heuristic h, reached by `direction`.
  bool push(std::uint64_t g, std::uint64_t h, std::uint32_t cell, std::uint32_t direction);
  void place(std::size_t heap_index, const HeapEntry& entry);  // stores and records the position
  // Puts `entry` at heap_index, or higher where its parents have larger keys (they move down).
  void sift_up(std::size_t heap_index, const HeapEntry& entry);
  std::uint32_t open_stamp() const { return 2 * search_id_; }
  std::uint32_t closed_stamp() const { return 2 * search_id_ + 1; }
  bool closed_mark(std::uint32_t cell) const {
    return (nodes_[cell].mark >> kDirectionBits) == closed_stamp();
  }

  AstarOptions options_;
  const Costmap* costmap_ = nullptr;
  std::vector<Node> nodes_;
  FixedVector<HeapEntry> heap_;
  std::uint32_t search_id_ = 0;
  SearchStatus status_ = SearchStatus::idle;
  bool field_mode_ = false;
  CellIndex start_;
  CellIndex goal_;
  std::uint32_t start_cell_ = 0;
  std::size_t expansions_ = 0;
  std::size_t popped_ = 0;
  std::size_t peak_open_entries_ = 0;
};

}  // namespace sae::algos
