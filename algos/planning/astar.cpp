#include "algos/planning/astar.hpp"

#include <algorithm>
#include <cmath>

namespace sae::algos {

namespace {
// Neighbour order: 4 straight then 4 diagonal. parent_direction_ stores the index of the step
// that led into a cell, so the predecessor is cell - step.
constexpr int kDx[8] = {1, -1, 0, 0, 1, -1, 1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, 1, -1, -1};
constexpr std::uint8_t kNoParent = 255;

// Min-heap order: smaller f first, then smaller h (deeper nodes first: fewer expansions on the
// many ties of an open floor), then the smaller cell index. A total order, so pops are
// deterministic.
template <typename Entry>
bool heap_after(const Entry& a, const Entry& b) {
  if (a.f != b.f) return a.f > b.f;
  if (a.h_tie != b.h_tie) return a.h_tie > b.h_tie;
  return a.cell > b.cell;
}
constexpr std::size_t kArity = 4;  // 4-ary heap: half the depth of a binary heap
}  // namespace

Status AstarOptions::validate() const {
  ValidationReport report("astar");
  report.require(max_nodes >= 1 && max_nodes <= (std::size_t{1} << 31),
                 "max_nodes = " + std::to_string(max_nodes) + " must lie in [1, 2^31] entries");
  return report.status();
}

const char* to_string(SearchStatus status) {
  switch (status) {
    case SearchStatus::idle:
      return "idle";
    case SearchStatus::running:
      return "running";
    case SearchStatus::found:
      return "found";
    case SearchStatus::no_path:
      return "no_path";
    case SearchStatus::capacity_reached:
      return "capacity_reached";
    case SearchStatus::invalid_endpoint:
      return "invalid_endpoint";
  }
  return "?";
}

std::size_t GridPlanner::bytes_required(const AstarOptions& options, std::size_t cell_count) {
  return cell_count * (sizeof(std::uint64_t) + sizeof(std::uint32_t) + sizeof(std::uint8_t)) +
         FixedVector<HeapEntry>::bytes_for(options.max_nodes);
}

Status GridPlanner::reserve(const AstarOptions& options, std::size_t cell_count) {
  const Status valid = options.validate();
  if (!valid) return valid;
  if (cell_count == 0 || cell_count > 0xFFFFFFFEu)
    return Status::error("astar: cell_count = " + std::to_string(cell_count) +
                         " must lie in [1, 2^32 - 2]");
  options_ = options;
  g_.assign(cell_count, 0);
  stamp_.assign(cell_count, 0);
  parent_direction_.assign(cell_count, kNoParent);
  heap_.reserve_capacity(options.max_nodes);
  search_id_ = 0;
  status_ = SearchStatus::idle;
  costmap_ = nullptr;
  return Status::ok();
}

std::uint64_t GridPlanner::octile_heuristic_units(CellIndex a, CellIndex b) {
  const std::uint64_t dx = static_cast<std::uint64_t>(std::abs(a.x - b.x));
  const std::uint64_t dy = static_cast<std::uint64_t>(std::abs(a.y - b.y));
  const std::uint64_t lo = std::min(dx, dy), hi = std::max(dx, dy);
  return Costmap::kPenaltyScale * (kStraightBase * (hi - lo) + kDiagonalBase * lo);
}

std::uint64_t GridPlanner::step_cost_units(const Costmap& costmap, CellIndex from, CellIndex to) {
  const int dx = to.x - from.x, dy = to.y - from.y;
  if (dx < -1 || dx > 1 || dy < -1 || dy > 1 || (dx == 0 && dy == 0)) return kNoStep;
  if (!costmap.contains(from) || costmap.lethal(to)) return kNoStep;
  const bool diagonal = dx != 0 && dy != 0;
  if (diagonal && (costmap.lethal({from.x + dx, from.y}) || costmap.lethal({from.x, from.y + dy})))
    return kNoStep;
  const std::uint64_t base = diagonal ? kDiagonalBase : kStraightBase;
  return base * (Costmap::kPenaltyScale + costmap.cost(to));
}

SearchStatus GridPlanner::begin(const Costmap& costmap, CellIndex start, CellIndex goal) {
  return begin_search(costmap, start, goal, false);
}

SearchStatus GridPlanner::begin_distance_field(const Costmap& costmap, CellIndex start) {
  return begin_search(costmap, start, start, true);
}

SearchStatus GridPlanner::begin_search(const Costmap& costmap, CellIndex start, CellIndex goal,
                                       bool field) {
  costmap_ = &costmap;
  field_mode_ = field;
  start_ = start;
  goal_ = goal;
  expansions_ = 0;
  popped_ = 0;
  heap_.clear();
  if (g_.empty() || !costmap.built() || costmap.cell_count() > g_.size()) {
    status_ = SearchStatus::invalid_endpoint;
    return status_;
  }
  if (!costmap.contains(start) || (!field && costmap.lethal(goal)) ||
      (!options_.allow_lethal_start && costmap.lethal(start))) {
    status_ = SearchStatus::invalid_endpoint;
    return status_;
  }
  // Two stamps per search (open, closed); restart the stamps before they wrap.
  if (search_id_ >= 0x7FFFFFFEu) {
    std::fill(stamp_.begin(), stamp_.end(), 0u);
    search_id_ = 0;
  }
  ++search_id_;
  const auto s = static_cast<std::uint32_t>(costmap.index(start));
  parent_direction_[s] = kNoParent;
  push(0, s, start);
  status_ = SearchStatus::running;
  return status_;
}

bool GridPlanner::push(std::uint64_t g, std::uint32_t cell, CellIndex c) {
  const std::uint64_t h = field_mode_ ? 0 : octile_heuristic_units(c, goal_);
  HeapEntry e{g + h, static_cast<std::uint32_t>(std::min<std::uint64_t>(h >> 6, 0xFFFFFFFFu)),
              cell};
  if (!heap_.push_back(e)) return false;
  g_[cell] = g;
  stamp_[cell] = 2 * search_id_;
  std::size_t i = heap_.size() - 1;
  while (i > 0) {
    const std::size_t parent = (i - 1) / kArity;
    const HeapEntry& p = heap_[parent];
    if (!heap_after(p, e)) break;
    heap_[i] = p;
    i = parent;
  }
  heap_[i] = e;
  return true;
}

SearchStatus GridPlanner::step(std::size_t max_expansions) {
  if (status_ != SearchStatus::running) return status_;
  const Costmap& map = *costmap_;
  const std::uint32_t goal_cell = static_cast<std::uint32_t>(map.index(goal_));
  const int width = map.width(), height = map.height();
  const std::uint8_t* cost = map.costs().data();
  std::ptrdiff_t offset[8];
  for (int d = 0; d < 8; ++d) offset[d] = kDx[d] + static_cast<std::ptrdiff_t>(kDy[d]) * width;
  std::size_t budget = max_expansions;
  while (budget > 0) {
    if (heap_.empty()) {
      status_ = field_mode_ ? SearchStatus::found : SearchStatus::no_path;
      return status_;
    }
    // Pop the minimum.
    const HeapEntry top = heap_[0];
    const HeapEntry last = heap_.back();
    heap_.pop_back();
    ++popped_;
    if (!heap_.empty()) {
      std::size_t i = 0;
      const std::size_t n = heap_.size();
      for (;;) {
        const std::size_t first = kArity * i + 1;
        if (first >= n) break;
        std::size_t best = first;
        const std::size_t end = std::min(first + kArity, n);
        for (std::size_t k = first + 1; k < end; ++k)
          if (heap_after(heap_[best], heap_[k])) best = k;
        if (!heap_after(last, heap_[best])) break;
        heap_[i] = heap_[best];
        i = best;
      }
      heap_[i] = last;
    }
    // h is fixed per cell, so a cell's first pop carries its smallest g; later entries for it
    // are stale duplicates.
    if (closed_mark(top.cell)) continue;
    const std::uint64_t top_g = g_[top.cell];
    stamp_[top.cell] = 2 * search_id_ + 1;
    ++expansions_;
    --budget;
    if (!field_mode_ && top.cell == goal_cell) {
      status_ = SearchStatus::found;
      return status_;
    }
    const CellIndex c = map.cell_of_index(top.cell);
    const bool interior = c.x > 0 && c.y > 0 && c.x < width - 1 && c.y < height - 1;
    for (std::uint8_t d = 0; d < 8; ++d) {
      const CellIndex n{c.x + kDx[d], c.y + kDy[d]};
      std::uint64_t step_cost;
      std::uint32_t ni;
      if (interior) {
        // Fast path: all eight neighbours exist; read the cost bytes directly.
        ni = static_cast<std::uint32_t>(static_cast<std::ptrdiff_t>(top.cell) + offset[d]);
        const std::uint8_t cn = cost[ni];
        if (cn == Costmap::kLethal) continue;
        if (d >= 4 &&
            (cost[static_cast<std::ptrdiff_t>(top.cell) + kDx[d]] == Costmap::kLethal ||
             cost[static_cast<std::ptrdiff_t>(top.cell) + kDy[d] * width] == Costmap::kLethal))
          continue;
        step_cost = (d < 4 ? std::uint64_t{kStraightBase} : std::uint64_t{kDiagonalBase}) *
                    (Costmap::kPenaltyScale + cn);
      } else {
        step_cost = step_cost_units(map, c, n);
        if (step_cost == kNoStep) continue;
        ni = static_cast<std::uint32_t>(map.index(n));
      }
      if (closed_mark(ni)) continue;
      const std::uint64_t g = top_g + step_cost;
      if (open_mark(ni) && g_[ni] <= g) continue;
      const std::uint8_t previous_direction = parent_direction_[ni];
      parent_direction_[ni] = d;
      if (!push(g, ni, n)) {
        parent_direction_[ni] = previous_direction;
        status_ = SearchStatus::capacity_reached;
        return status_;
      }
    }
  }
  return status_;
}

bool GridPlanner::settled(CellIndex c) const {
  if (costmap_ == nullptr || status_ == SearchStatus::idle ||
      status_ == SearchStatus::invalid_endpoint || !costmap_->contains(c))
    return false;
  return closed_mark(static_cast<std::uint32_t>(costmap_->index(c)));
}

std::uint64_t GridPlanner::cost_units(CellIndex c) const {
  if (!settled(c)) return kNoStep;
  return g_[costmap_->index(c)];
}

double GridPlanner::cost_units_to_m(std::uint64_t units) const {
  const double resolution = costmap_ != nullptr ? costmap_->resolution_m() : 0.0;
  return static_cast<double>(units) * resolution /
         (static_cast<double>(kStraightBase) * static_cast<double>(Costmap::kPenaltyScale));
}

PathSummary GridPlanner::summarize_path(CellIndex target) const {
  PathSummary summary;
  if (!settled(target)) return summary;
  const Costmap& map = *costmap_;
  std::size_t straight = 0, diagonal = 0, count = 1;
  std::uint32_t cell = static_cast<std::uint32_t>(map.index(target));
  while (parent_direction_[cell] != kNoParent) {
    const std::uint8_t d = parent_direction_[cell];
    if (d < 4)
      ++straight;
    else
      ++diagonal;
    const CellIndex c = map.cell_of_index(cell);
    cell = static_cast<std::uint32_t>(map.index({c.x - kDx[d], c.y - kDy[d]}));
    ++count;
  }
  summary.cell_count = count;
  summary.length_m = map.resolution_m() * (static_cast<double>(straight) +
                                           std::sqrt(2.0) * static_cast<double>(diagonal));
  summary.cost_units = g_[map.index(target)];
  return summary;
}

PathResult GridPlanner::extract_path(CellIndex target, FixedVector<CellIndex>& cells) const {
  cells.clear();
  if (!settled(target)) return PathResult::not_reached;
  const Costmap& map = *costmap_;
  const std::size_t count = summarize_path(target).cell_count;
  if (!cells.resize(count)) return PathResult::capacity;
  std::uint32_t cell = static_cast<std::uint32_t>(map.index(target));
  for (std::size_t k = count; k-- > 0;) {
    const CellIndex c = map.cell_of_index(cell);
    cells[k] = c;
    const std::uint8_t d = parent_direction_[cell];
    if (d == kNoParent) break;
    cell = static_cast<std::uint32_t>(map.index({c.x - kDx[d], c.y - kDy[d]}));
  }
  return PathResult::ok;
}

PathResult GridPlanner::extract_path_points(CellIndex target, FixedVector<Point2>& points) const {
  points.clear();
  if (!settled(target)) return PathResult::not_reached;
  const Costmap& map = *costmap_;
  const std::size_t count = summarize_path(target).cell_count;
  if (!points.resize(count)) return PathResult::capacity;
  std::uint32_t cell = static_cast<std::uint32_t>(map.index(target));
  for (std::size_t k = count; k-- > 0;) {
    const CellIndex c = map.cell_of_index(cell);
    points[k] = map.center_of(c);
    const std::uint8_t d = parent_direction_[cell];
    if (d == kNoParent) break;
    cell = static_cast<std::uint32_t>(map.index({c.x - kDx[d], c.y - kDy[d]}));
  }
  return PathResult::ok;
}

double GridPlanner::path_length_m(const FixedVector<CellIndex>& cells, double resolution_m) {
  std::size_t straight = 0, diagonal = 0;
  for (std::size_t k = 1; k < cells.size(); ++k) {
    const bool diag = cells[k].x != cells[k - 1].x && cells[k].y != cells[k - 1].y;
    if (diag)
      ++diagonal;
    else
      ++straight;
  }
  return resolution_m *
         (static_cast<double>(straight) + std::sqrt(2.0) * static_cast<double>(diagonal));
}

std::uint64_t GridPlanner::path_cost_units(const Costmap& costmap,
                                           const FixedVector<CellIndex>& cells) {
  std::uint64_t total = 0;
  for (std::size_t k = 1; k < cells.size(); ++k) {
    const std::uint64_t c = step_cost_units(costmap, cells[k - 1], cells[k]);
    if (c == kNoStep) return kNoStep;
    total += c;
  }
  return total;
}

}  // namespace sae::algos
