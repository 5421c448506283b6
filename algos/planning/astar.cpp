#include "algos/planning/astar.hpp"

#include <algorithm>
#include <cmath>

#include "hal/support/enum_name.hpp"

namespace sae::algos {

namespace {
// Neighbour order: 4 straight then 4 diagonal. The low bits of Node::mark store the index of the
// step that led into a cell, so the predecessor is cell - step.
constexpr int kDx[8] = {1, -1, 0, 0, 1, -1, 1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, 1, -1, -1};

// Min-heap order: smaller f first, then smaller h (deeper nodes first: fewer expansions on the
// many ties of an open floor), then the smaller cell index, as one 128-bit key. A total order
// with distinct keys (a cell is pushed again only with a smaller g), so every correct priority
// queue pops the same sequence: the search is deterministic.
__extension__ typedef unsigned __int128 HeapKey;
template <typename Entry>
HeapKey heap_key(const Entry& e) {
  return (static_cast<HeapKey>(e.f) << 64) | e.order;
}
constexpr std::size_t kArity = 4;  // 4-ary heap: half the depth of a binary heap

std::uint64_t octile_units(int dx, int dy) {
  const std::uint64_t ax = static_cast<std::uint64_t>(dx < 0 ? -dx : dx);
  const std::uint64_t ay = static_cast<std::uint64_t>(dy < 0 ? -dy : dy);
  const std::uint64_t lo = ax < ay ? ax : ay, hi = ax < ay ? ay : ax;
  return Costmap::kPenaltyScale *
         (GridPlanner::kStraightBase * (hi - lo) + GridPlanner::kDiagonalBase * lo);
}
}  // namespace

Status AstarOptions::validate() const {
  ValidationReport report("astar");
  report.require(max_nodes >= 1 && max_nodes <= (std::size_t{1} << 31),
                 "max_nodes = " + std::to_string(max_nodes) + " must lie in [1, 2^31] entries");
  return report.status();
}

const char* to_string(SearchStatus status) {
  return enum_name(status,
                   {"idle", "running", "found", "no_path", "capacity_reached", "invalid_endpoint"});
}

std::size_t GridPlanner::bytes_required(const AstarOptions& options, std::size_t cell_count) {
  return cell_count * sizeof(Node) + FixedVector<HeapEntry>::bytes_for(options.max_nodes);
}

Status GridPlanner::reserve(const AstarOptions& options, std::size_t cell_count) {
  const Status valid = options.validate();
  if (!valid) return valid;
  if (cell_count == 0 || cell_count > 0xFFFFFFFEu)
    return Status::error("astar: cell_count = " + std::to_string(cell_count) +
                         " must lie in [1, 2^32 - 2]");
  options_ = options;
  nodes_.assign(cell_count, Node{});
  heap_.reserve_capacity(options.max_nodes);
  search_id_ = 0;
  peak_open_entries_ = 0;
  status_ = SearchStatus::idle;
  costmap_ = nullptr;
  return Status::ok();
}

std::uint64_t GridPlanner::octile_heuristic_units(CellIndex a, CellIndex b) {
  return octile_units(a.x - b.x, a.y - b.y);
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
  if (nodes_.empty() || !costmap.built() || costmap.cell_count() > nodes_.size()) {
    status_ = SearchStatus::invalid_endpoint;
    return status_;
  }
  if (!costmap.contains(start) || (!field && costmap.lethal(goal)) ||
      (!options_.allow_lethal_start && costmap.lethal(start))) {
    status_ = SearchStatus::invalid_endpoint;
    return status_;
  }
  // Two stamps per search (open, closed); restart the stamps before they wrap.
  if (search_id_ >= kSearchesPerStampEpoch) {
    for (Node& n : nodes_) n.mark = 0;
    search_id_ = 0;
  }
  ++search_id_;
  start_cell_ = static_cast<std::uint32_t>(costmap.index(start));
  push(0, heuristic(start.x, start.y), start_cell_, 0);
  status_ = SearchStatus::running;
  return status_;
}

inline std::uint64_t GridPlanner::heuristic(int x, int y) const {
  return field_mode_ ? 0 : octile_units(x - goal_.x, y - goal_.y);
}

inline void GridPlanner::place(std::size_t i, const HeapEntry& e) {
  heap_[i] = e;
  nodes_[static_cast<std::uint32_t>(e.order)].value = static_cast<std::uint32_t>(i);
}

inline void GridPlanner::sift_up(std::size_t i, const HeapEntry& e) {
  const HeapKey key = heap_key(e);
  while (i > 0) {
    const std::size_t parent = (i - 1) / kArity;
    if (!(key < heap_key(heap_[parent]))) break;
    place(i, heap_[parent]);
    i = parent;
  }
  place(i, e);
}

inline bool GridPlanner::push(std::uint64_t g, std::uint64_t h, std::uint32_t cell,
                              std::uint32_t direction) {
  const std::uint64_t h_tie = std::min<std::uint64_t>(h >> 6, 0xFFFFFFFFu);
  const HeapEntry e{g + h, (h_tie << 32) | cell};
  Node& node = nodes_[cell];
  std::size_t i;
  if ((node.mark >> kDirectionBits) == open_stamp()) {
    // Already open with a larger g: decrease its key in place (a smaller key only moves up).
    i = node.value;
  } else {
    if (!heap_.push_back(e)) return false;
    i = heap_.size() - 1;
    if (heap_.size() > peak_open_entries_) peak_open_entries_ = heap_.size();
  }
  node.mark = (open_stamp() << kDirectionBits) | direction;
  sift_up(i, e);
  return true;
}

SearchStatus GridPlanner::step(std::size_t max_expansions) {
  if (status_ != SearchStatus::running) return status_;
  const Costmap& map = *costmap_;
  const std::uint32_t goal_cell = static_cast<std::uint32_t>(map.index(goal_));
  const int width = map.width(), height = map.height();
  const std::uint8_t* cost = map.costs().data();
  Node* nodes = nodes_.data();
  const std::uint32_t closed_mark_base = closed_stamp() << kDirectionBits;
  const std::uint32_t open_stamp_value = open_stamp();
  std::ptrdiff_t offset[8];
  for (int d = 0; d < 8; ++d) offset[d] = kDx[d] + static_cast<std::ptrdiff_t>(kDy[d]) * width;
  std::size_t budget = max_expansions;
  while (budget > 0) {
    if (heap_.empty()) {
      status_ = field_mode_ ? SearchStatus::found : SearchStatus::no_path;
      return status_;
    }
    // Pop the minimum (Floyd's bottom-up variant): move the hole at the root down to a leaf
    // along the smallest children, chosen branch-free (an open list's comparisons are
    // unpredictable), then put the last entry into the hole and sift it up, which is usually at
    // most a level since the last entry is among the largest.
    HeapEntry* heap = heap_.data();
    const HeapEntry top = heap[0];
    const HeapEntry last = heap[heap_.size() - 1];
    heap_.pop_back();
    ++popped_;
    const std::size_t n = heap_.size();
    if (n > 0) {
      std::size_t i = 0;
      for (;;) {
        const std::size_t first = kArity * i + 1;
        if (first + kArity > n) break;
        const HeapKey k0 = heap_key(heap[first]), k1 = heap_key(heap[first + 1]);
        const HeapKey k2 = heap_key(heap[first + 2]), k3 = heap_key(heap[first + 3]);
        const bool b01 = k1 < k0, b23 = k3 < k2;
        const std::size_t i01 = first + (b01 ? 1 : 0), i23 = first + (b23 ? 3 : 2);
        const HeapKey m01 = b01 ? k1 : k0, m23 = b23 ? k3 : k2;
        const std::size_t best = m23 < m01 ? i23 : i01;
        place(i, heap[best]);
        i = best;
      }
      // A last, partly filled group of children (the heap's final entries).
      const std::size_t first = kArity * i + 1;
      if (first < n) {
        std::size_t best = first;
        HeapKey best_key = heap_key(heap[first]);
        for (std::size_t k = first + 1; k < n; ++k) {
          const HeapKey key = heap_key(heap[k]);
          if (key < best_key) {
            best_key = key;
            best = k;
          }
        }
        place(i, heap[best]);
        i = best;
      }
      sift_up(i, last);
    }
    const std::uint32_t top_cell = static_cast<std::uint32_t>(top.order);
    if (n > 0) {
      // The next top is most often the next cell expanded: start loading its neighbourhood
      // (three rows of nodes) while this one is worked on.
      const std::size_t next = static_cast<std::uint32_t>(heap[0].order);
      if (next >= static_cast<std::size_t>(width) + 1 &&
          next + static_cast<std::size_t>(width) + 1 < nodes_.size()) {
        __builtin_prefetch(&nodes[next - static_cast<std::size_t>(width) - 1]);
        __builtin_prefetch(&nodes[next - 1]);
        __builtin_prefetch(&nodes[next + static_cast<std::size_t>(width) - 1]);
      }
    }
    Node& top_node = nodes[top_cell];
    // Every open cell has exactly one entry (keys are decreased in place), so the top is never
    // a closed cell.
    const CellIndex c = map.cell_of_index(top_cell);
    const std::uint64_t top_g = top.f - heuristic(c.x, c.y);
    if (top_g > 0xFFFFFFFFu) {
      // The closed record holds 32 bits of cost: leave the cell open and stop.
      status_ = SearchStatus::capacity_reached;
      return status_;
    }
    top_node.value = static_cast<std::uint32_t>(top_g);
    top_node.mark = closed_mark_base | (top_node.mark & kDirectionMask);
    ++expansions_;
    --budget;
    if (!field_mode_ && top_cell == goal_cell) {
      status_ = SearchStatus::found;
      return status_;
    }
    const bool interior = c.x > 0 && c.y > 0 && c.x < width - 1 && c.y < height - 1;
    // Lethal flags of the four straight neighbours: the diagonal steps' corner test reads them.
    bool straight_lethal[4] = {false, false, false, false};
    if (interior)
      for (int d = 0; d < 4; ++d)
        straight_lethal[d] =
            cost[static_cast<std::ptrdiff_t>(top_cell) + offset[d]] == Costmap::kLethal;
    for (std::uint8_t d = 0; d < 8; ++d) {
      const int nx = c.x + kDx[d], ny = c.y + kDy[d];
      std::uint64_t step_cost;
      std::uint32_t ni;
      if (interior) {
        // Fast path: all eight neighbours exist; read the cost bytes directly.
        ni = static_cast<std::uint32_t>(static_cast<std::ptrdiff_t>(top_cell) + offset[d]);
        const std::uint8_t cn = cost[ni];
        if (cn == Costmap::kLethal) continue;
        if (d >= 4 && (straight_lethal[kDx[d] > 0 ? 0 : 1] || straight_lethal[kDy[d] > 0 ? 2 : 3]))
          continue;
        step_cost = (d < 4 ? std::uint64_t{kStraightBase} : std::uint64_t{kDiagonalBase}) *
                    (Costmap::kPenaltyScale + cn);
      } else {
        step_cost = step_cost_units(map, c, {nx, ny});
        if (step_cost == kNoStep) continue;
        ni = static_cast<std::uint32_t>(map.index({nx, ny}));
      }
      const Node& neighbour = nodes[ni];
      const std::uint32_t neighbour_stamp = neighbour.mark >> kDirectionBits;
      if (neighbour_stamp == open_stamp_value + 1) continue;  // closed
      const std::uint64_t g = top_g + step_cost;
      const std::uint64_t h = heuristic(nx, ny);
      // An open cell's g is its entry's f minus the same heuristic: compare the f values.
      if (neighbour_stamp == open_stamp_value && heap[neighbour.value].f <= g + h) continue;
      if (!push(g, h, ni, d)) {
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
  return nodes_[costmap_->index(c)].value;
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
  while (cell != start_cell_) {
    const std::uint32_t d = nodes_[cell].mark & kDirectionMask;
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
  summary.cost_units = nodes_[map.index(target)].value;
  return summary;
}

template <class T, class ToOutput>
PathResult GridPlanner::extract(CellIndex target, FixedVector<T>& out,
                                const ToOutput& to_output) const {
  out.clear();
  if (!settled(target)) return PathResult::not_reached;
  const Costmap& map = *costmap_;
  const std::size_t count = summarize_path(target).cell_count;
  if (!out.resize(count)) return PathResult::capacity;
  std::uint32_t cell = static_cast<std::uint32_t>(map.index(target));
  for (std::size_t k = count; k-- > 0;) {
    const CellIndex c = map.cell_of_index(cell);
    out[k] = to_output(c);
    if (cell == start_cell_) break;
    const std::uint32_t d = nodes_[cell].mark & kDirectionMask;
    cell = static_cast<std::uint32_t>(map.index({c.x - kDx[d], c.y - kDy[d]}));
  }
  return PathResult::ok;
}

PathResult GridPlanner::extract_path(CellIndex target, FixedVector<CellIndex>& cells) const {
  return extract(target, cells, [](CellIndex c) { return c; });
}

PathResult GridPlanner::extract_path_points(CellIndex target, FixedVector<Point2>& points) const {
  return extract(target, points, [this](CellIndex c) { return costmap_->center_of(c); });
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
