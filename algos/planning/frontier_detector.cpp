// Wavefront frontier detection: the full detection in slices, the incremental update of the
// frontiers inside a changed box, and the frontier clustering both share. Over 600 lines on
// purpose: the two detections must agree cell for cell (tests compare them), so they share one
// file's helpers and the detector's reserved queues.
#include "algos/planning/frontier_detector.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "hal/support/enum_name.hpp"

namespace sae::algos {

namespace {
constexpr int kDx4[4] = {1, -1, 0, 0};
constexpr int kDy4[4] = {0, 0, 1, -1};
constexpr int kDx8[8] = {1, -1, 0, 0, 1, -1, 1, -1};
constexpr int kDy8[8] = {0, 0, 1, -1, 1, 1, -1, -1};

bool boxes_overlap(const CellBox& a, const CellBox& b) {
  return !a.empty() && !b.empty() && a.min_x <= b.max_x && b.min_x <= a.max_x &&
         a.min_y <= b.max_y && b.min_y <= a.max_y;
}
}  // namespace

Status FrontierOptions::validate() const {
  ValidationReport report("frontier detector");
  report.require_range("min_frontier_size_m", min_frontier_size_m, 0.0, 100.0, "m");
  report.require(max_frontiers >= 1 && max_frontiers < FrontierDetector::kNoFrontier,
                 "max_frontiers = " + std::to_string(max_frontiers) + " must lie in [1, 65534]");
  report.require(max_frontier_cells >= 1 && max_frontier_cells <= (std::size_t{1} << 31),
                 "max_frontier_cells = " + std::to_string(max_frontier_cells) +
                     " must lie in [1, 2^31] cells");
  report.require(
      max_region_cells >= 1 && max_region_cells <= (std::size_t{1} << 31),
      "max_region_cells = " + std::to_string(max_region_cells) + " must lie in [1, 2^31] cells");
  report.require_range("start_search_radius_m", start_search_radius_m, 0.0, 5.0, "m");
  report.require_range("split_check_margin_m", split_check_margin_m, 0.0, 10.0, "m");
  report.require(max_split_check_cells >= 1 && max_split_check_cells <= (std::size_t{1} << 31),
                 "max_split_check_cells = " + std::to_string(max_split_check_cells) +
                     " must lie in [1, 2^31] cells");
  report.require(
      max_incremental_box_cells >= 1 && max_incremental_box_cells <= (std::size_t{1} << 31),
      "max_incremental_box_cells = " + std::to_string(max_incremental_box_cells) +
          " must lie in [1, 2^31] cells");
  return report.status();
}

const char* to_string(FrontierStatus status) {
  return enum_name(status, {"ok", "no_free_start", "frontier_capacity", "cell_capacity",
                            "not_reserved", "size_mismatch"});
}

const char* to_string(FullDetectionReason reason) {
  return enum_name(reason, {"none", "requested", "first", "after_capacity", "region_split",
                            "split_window", "large_change", "region_queue", "start_outside"});
}

std::size_t FrontierDetector::bytes_required(const FrontierOptions& options, int width_cells,
                                             int height_cells) {
  if (width_cells <= 0 || height_cells <= 0) return 0;
  const std::size_t cells =
      static_cast<std::size_t>(width_cells) * static_cast<std::size_t>(height_cells);
  return cells * (sizeof(std::int32_t) + sizeof(std::uint16_t) + sizeof(std::uint8_t)) +
         FixedVector<std::uint32_t>::bytes_for(std::min(cells, options.max_region_cells)) +
         2 * FixedVector<CellIndex>::bytes_for(options.max_frontier_cells) +
         2 * FixedVector<Frontier>::bytes_for(options.max_frontiers);
}

Status FrontierDetector::reserve(const FrontierOptions& options, int width_cells,
                                 int height_cells) {
  const Status valid = options.validate();
  if (!valid) return valid;
  if (width_cells <= 0 || height_cells <= 0)
    return Status::error("frontier detector: width and height must be positive cell counts");
  const std::size_t cells =
      static_cast<std::size_t>(width_cells) * static_cast<std::size_t>(height_cells);
  if (cells >= 0xFFFFFFFFu) return Status::error("frontier detector: grid too large");
  options_ = options;
  width_ = width_cells;
  height_ = height_cells;
  distance_.assign(cells, -1);
  label_.assign(cells, kNoFrontier);
  visited_.assign(cells, 0);
  generation_ = 0;
  queue_.reserve_capacity(std::min(cells, options.max_region_cells));
  pool_.reserve_capacity(options.max_frontier_cells);
  spare_pool_.reserve_capacity(options.max_frontier_cells);
  frontiers_.reserve_capacity(options.max_frontiers);
  spare_frontiers_.reserve_capacity(options.max_frontiers);
  detected_ = false;
  needs_full_ = true;
  last_status_ = FrontierStatus::ok;
  return Status::ok();
}

FrontierStatus FrontierDetector::check_geometry(const OccupancyGrid& grid) const {
  if (distance_.empty()) return FrontierStatus::not_reserved;
  if (grid.width() != width_ || grid.height() != height_) return FrontierStatus::size_mismatch;
  return FrontierStatus::ok;
}

bool FrontierDetector::find_start(const OccupancyGrid& grid, CellIndex robot_cell,
                                  CellIndex& start) const {
  if (grid.contains(robot_cell) && grid.state(robot_cell) == CellState::free) {
    start = robot_cell;
    return true;
  }
  const int r = start_radius_cells_;
  bool found = false;
  long best_d2 = 0;
  std::size_t best_index = 0;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const long d2 = static_cast<long>(dx) * dx + static_cast<long>(dy) * dy;
      if (d2 > static_cast<long>(r) * r) continue;
      const CellIndex c{robot_cell.x + dx, robot_cell.y + dy};
      if (!grid.contains(c) || grid.state(c) != CellState::free) continue;
      const std::size_t i = grid.index(c);
      if (!found || d2 < best_d2 || (d2 == best_d2 && i < best_index)) {
        found = true;
        best_d2 = d2;
        best_index = i;
        start = c;
      }
    }
  }
  return found;
}

bool FrontierDetector::is_frontier_cell(const OccupancyGrid& grid, std::size_t i) const {
  if (grid.state_at(i) != CellState::unknown) return false;
  const CellIndex c = cell_of_index(i);
  for (int d = 0; d < 4; ++d) {
    const CellIndex n{c.x + kDx4[d], c.y + kDy4[d]};
    if (contains(n) && distance_[index(n)] >= 0) return true;
  }
  return false;
}

void FrontierDetector::next_generation() {
  if (generation_ == 0xFFu) {
    std::fill(visited_.begin(), visited_.end(), std::uint8_t{0});
    generation_ = 0;
  }
  ++generation_;
}

FrontierDetector::GrowResult FrontierDetector::grow(const OccupancyGrid& grid, std::size_t seed,
                                                    FixedVector<CellIndex>& pool, Frontier& out) {
  const std::size_t first = pool.size();
  visited_[seed] = generation_;
  if (!pool.push_back(cell_of_index(seed))) return GrowResult::capacity;
  // The pool segment itself is the inner BFS queue.
  for (std::size_t k = first; k < pool.size(); ++k) {
    const CellIndex c = pool[k];
    for (int d = 0; d < 8; ++d) {
      const CellIndex n{c.x + kDx8[d], c.y + kDy8[d]};
      if (!contains(n)) continue;
      const std::size_t ni = index(n);
      if (visited_[ni] == generation_ || label_[ni] != kNoFrontier) continue;
      if (!is_frontier_cell(grid, ni)) continue;
      visited_[ni] = generation_;
      if (!pool.push_back(n)) {
        stats_.inner_cells += pool.size() - first;
        pool.resize(first);
        return GrowResult::capacity;
      }
    }
  }
  const std::size_t count = pool.size() - first;
  stats_.inner_cells += count;
  if (count < min_cells_) {
    pool.resize(first);
    return GrowResult::too_small;
  }
  // Integer sums: the centroid does not depend on the order the cells were found in.
  std::int64_t sum_x = 0, sum_y = 0;
  std::uint32_t min_index = 0xFFFFFFFFu;
  CellBox bounds;
  bool have_from = false;
  std::int32_t best_distance = 0;
  std::size_t best_from = 0;
  for (std::size_t k = first; k < pool.size(); ++k) {
    const CellIndex c = pool[k];
    sum_x += c.x;
    sum_y += c.y;
    min_index = std::min(min_index, static_cast<std::uint32_t>(index(c)));
    bounds.include(c);
    for (int d = 0; d < 4; ++d) {
      const CellIndex n{c.x + kDx4[d], c.y + kDy4[d]};
      if (!contains(n)) continue;
      const std::size_t ni = index(n);
      const std::int32_t dist = distance_[ni];
      if (dist < 0) continue;
      if (!have_from || dist < best_distance || (dist == best_distance && ni < best_from)) {
        have_from = true;
        best_distance = dist;
        best_from = ni;
      }
    }
  }
  const double n = static_cast<double>(count);
  const double res = grid.resolution_m();
  out.first_cell = static_cast<std::uint32_t>(first);
  out.cell_count = static_cast<std::uint32_t>(count);
  out.centroid = {grid.origin().x + (static_cast<double>(sum_x) / n + 0.5) * res,
                  grid.origin().y + (static_cast<double>(sum_y) / n + 0.5) * res};
  // The cell nearest the centroid, in integer half-cell units (the mean rounded down to one), so
  // no rounding of doubles decides it; ties go to the smaller cell index, independent of the
  // order the cells were found in.
  const std::int64_t twice_mean_x = (2 * sum_x) / static_cast<std::int64_t>(count);
  const std::int64_t twice_mean_y = (2 * sum_y) / static_cast<std::int64_t>(count);
  std::int64_t best_anchor_d2 = -1;
  std::size_t anchor_index = 0;
  CellIndex anchor_cell{};
  for (std::size_t k = first; k < pool.size(); ++k) {
    const CellIndex c = pool[k];
    const std::int64_t dx = 2 * static_cast<std::int64_t>(c.x) - twice_mean_x;
    const std::int64_t dy = 2 * static_cast<std::int64_t>(c.y) - twice_mean_y;
    const std::int64_t d2 = dx * dx + dy * dy;
    const std::size_t ci = index(c);
    if (best_anchor_d2 < 0 || d2 < best_anchor_d2 || (d2 == best_anchor_d2 && ci < anchor_index)) {
      best_anchor_d2 = d2;
      anchor_index = ci;
      anchor_cell = c;
    }
  }
  out.anchor = {grid.origin().x + (anchor_cell.x + 0.5) * res,
                grid.origin().y + (anchor_cell.y + 0.5) * res};
  out.size_m = n * res;
  out.reached_from = cell_of_index(best_from);
  out.bfs_distance_cells = static_cast<std::uint32_t>(best_distance);
  out.min_cell_index = min_index;
  out.bounds = bounds;
  return GrowResult::grown;
}

FrontierStatus FrontierDetector::finish(FrontierStatus status) {
  std::sort(frontiers_.begin(), frontiers_.end(), [](const Frontier& a, const Frontier& b) {
    if (a.bfs_distance_cells != b.bfs_distance_cells)
      return a.bfs_distance_cells < b.bfs_distance_cells;
    return a.min_cell_index < b.min_cell_index;
  });
  for (std::size_t f = 0; f < frontiers_.size(); ++f) {
    const Frontier& fr = frontiers_[f];
    for (std::uint32_t k = 0; k < fr.cell_count; ++k)
      label_[index(pool_[fr.first_cell + k])] = static_cast<std::uint16_t>(f);
  }
  detected_ = true;
  needs_full_ = status != FrontierStatus::ok;
  last_status_ = status;
  return status;
}

FrontierStatus FrontierDetector::detect(const OccupancyGrid& grid, CellIndex robot_cell) {
  FrontierStatus status = FrontierStatus::ok;
  std::uint64_t work_units = 0;
  if (begin_detect(grid, robot_cell, status)) return status;
  while (!step(grid, static_cast<std::size_t>(-1), work_units, status)) {
  }
  return status;
}

FrontierStatus FrontierDetector::update(const OccupancyGrid& grid, CellIndex robot_cell,
                                        CellBox changed) {
  FrontierStatus status = FrontierStatus::ok;
  std::uint64_t work_units = 0;
  if (begin_update(grid, robot_cell, changed, status)) return status;
  while (!step(grid, static_cast<std::size_t>(-1), work_units, status)) {
  }
  return status;
}

bool FrontierDetector::begin_detect(const OccupancyGrid& grid, CellIndex robot_cell,
                                    FrontierStatus& status) {
  stats_ = FrontierStats{};
  return start_full(grid, robot_cell, FullDetectionReason::requested, status);
}

bool FrontierDetector::start_full(const OccupancyGrid& grid, CellIndex robot_cell,
                                  FullDetectionReason reason, FrontierStatus& status) {
  phase_ = Phase::idle;
  status = check_geometry(grid);
  if (status != FrontierStatus::ok) return true;
  // The stats of the incremental attempt that led here (its split check) are kept.
  stats_.full_detection = true;
  stats_.reason = reason;
  stats_.kept_frontiers = 0;
  const double res = grid.resolution_m();
  min_cells_ = std::max<std::uint32_t>(
      1, static_cast<std::uint32_t>(std::ceil(options_.min_frontier_size_m / res - 1e-9)));
  start_radius_cells_ = static_cast<int>(std::floor(options_.start_search_radius_m / res + 1e-9));
  for (const Frontier& f : frontiers_)
    for (std::uint32_t k = 0; k < f.cell_count; ++k)
      label_[index(pool_[f.first_cell + k])] = kNoFrontier;
  frontiers_.clear();
  pool_.clear();
  // The start is chosen on the grid as it is now; the search follows in step().
  if (!find_start(grid, robot_cell, start_)) {
    std::fill(distance_.begin(), distance_.end(), -1);
    status = finish(FrontierStatus::no_free_start);
    return true;
  }
  phase_ = Phase::clearing;
  phase_next_ = 0;
  region_status_ = FrontierStatus::ok;
  return false;
}

bool FrontierDetector::step(const OccupancyGrid& grid, std::size_t max_work,
                            std::uint64_t& work_units, FrontierStatus& status) {
  if (phase_ == Phase::idle) {
    status = last_status_;
    return true;
  }
  status = check_geometry(grid);
  if (status != FrontierStatus::ok) {
    phase_ = Phase::idle;
    return true;
  }
  std::size_t work = 0;
  const auto spent = [&] { return work >= max_work; };
  if (phase_ == Phase::clearing) {
    // Resetting a distance is a store of four bytes: sixteen of them count as one cell of work.
    const std::size_t cells = distance_.size();
    const std::size_t chunk = max_work >= cells / 16 + 1 ? cells : max_work * 16;
    const std::size_t end = std::min(cells, phase_next_ + chunk);
    std::fill(distance_.begin() + static_cast<std::ptrdiff_t>(phase_next_),
              distance_.begin() + static_cast<std::ptrdiff_t>(end), -1);
    work += (end - phase_next_ + 15) / 16;
    stats_.cleared_cells += end - phase_next_;
    phase_next_ = end;
    if (phase_next_ < cells) {
      work_units += work;
      return false;
    }
    queue_.clear();
    distance_[index(start_)] = 0;
    queue_.push_back(static_cast<std::uint32_t>(index(start_)));
    phase_ = Phase::region;
    phase_next_ = 0;
  }
  if (phase_ == Phase::region) {
    // Outer BFS over R. A region larger than the queue is searched as far as the queue holds
    // (cells outside it stay out of R): cell_capacity, and the next call searches again in full.
    while (phase_next_ < queue_.size() && region_status_ == FrontierStatus::ok && !spent()) {
      ++work;
      if (!expand_region(grid, queue_[phase_next_++], nullptr))
        region_status_ = FrontierStatus::cell_capacity;
    }
    stats_.outer_cells = queue_.size();
    if (phase_next_ < queue_.size() && region_status_ == FrontierStatus::ok) {
      work_units += work;
      return false;
    }
    // Inner BFS from every unknown 4-neighbour of R, in outer BFS order.
    next_generation();
    phase_ = Phase::frontiers;
    phase_next_ = 0;
  }
  // Frontier growth: one frontier at a time (a frontier holds at most max_frontier_cells).
  FrontierStatus grown = FrontierStatus::ok;
  while (phase_next_ < queue_.size() && grown == FrontierStatus::ok && !spent()) {
    const CellIndex c = cell_of_index(queue_[phase_next_++]);
    ++work;
    for (int d = 0; d < 4; ++d) {
      const CellIndex n{c.x + kDx4[d], c.y + kDy4[d]};
      if (!contains(n)) continue;
      const std::size_t ni = index(n);
      if (visited_[ni] == generation_ || grid.state_at(ni) != CellState::unknown) continue;
      Frontier f;
      const std::size_t inner_before = stats_.inner_cells;
      const GrowResult r = grow(grid, ni, pool_, f);
      work += stats_.inner_cells - inner_before;
      if (r == GrowResult::capacity) {
        grown = FrontierStatus::cell_capacity;
        break;
      }
      if (r == GrowResult::grown && !frontiers_.push_back(f)) {
        pool_.resize(f.first_cell);
        grown = FrontierStatus::frontier_capacity;
        break;
      }
    }
  }
  work_units += work;
  if (phase_next_ < queue_.size() && grown == FrontierStatus::ok) return false;
  phase_ = Phase::idle;
  status = finish(grown != FrontierStatus::ok ? grown : region_status_);
  return true;
}

bool FrontierDetector::expand_region(const OccupancyGrid& grid, std::uint32_t i, CellBox* grown) {
  const CellIndex c = cell_of_index(i);
  const std::int32_t next = distance_[i] + 1;
  for (int d = 0; d < 4; ++d) {
    const CellIndex n{c.x + kDx4[d], c.y + kDy4[d]};
    if (!contains(n)) continue;
    const std::size_t ni = index(n);
    if (distance_[ni] >= 0 || grid.state_at(ni) != CellState::free) continue;
    if (!queue_.push_back(static_cast<std::uint32_t>(ni))) return false;
    distance_[ni] = next;
    if (grown != nullptr) grown->include(n);
  }
  return true;
}

bool FrontierDetector::beside_leaving_cell(const OccupancyGrid& grid, CellIndex c) const {
  for (int d = 0; d < 4; ++d) {
    const CellIndex n{c.x + kDx4[d], c.y + kDy4[d]};
    if (contains(n) && leaves_region(grid, index(n))) return true;
  }
  return false;
}

bool FrontierDetector::region_still_connected(const OccupancyGrid& grid, const CellBox& box) {
  // Any path through R that crossed the leaving cells enters and leaves them at cells of R beside
  // them (the seeds); if the seeds connect to each other through what stays of R, so does every
  // such path, and R stays one region. The search is confined to a window round the box.
  CellBox window = box.expanded(split_margin_cells_);
  window.min_x = std::max(window.min_x, 0);
  window.min_y = std::max(window.min_y, 0);
  window.max_x = std::min(window.max_x, width_ - 1);
  window.max_y = std::min(window.max_y, height_ - 1);
  CellBox seeds_box = box.expanded(1);
  seeds_box.min_x = std::max(seeds_box.min_x, 0);
  seeds_box.min_y = std::max(seeds_box.min_y, 0);
  seeds_box.max_x = std::min(seeds_box.max_x, width_ - 1);
  seeds_box.max_y = std::min(seeds_box.max_y, height_ - 1);
  std::size_t seeds = 0;
  std::size_t first_seed = 0;
  for (int y = seeds_box.min_y; y <= seeds_box.max_y; ++y)
    for (int x = seeds_box.min_x; x <= seeds_box.max_x; ++x) {
      const std::size_t i = index({x, y});
      if (!in_region_after(grid, i) || !beside_leaving_cell(grid, {x, y})) continue;
      if (seeds == 0) first_seed = i;
      ++seeds;
    }
  stats_.split_check_cells += static_cast<std::size_t>(seeds_box.max_x - seeds_box.min_x + 1) *
                              static_cast<std::size_t>(seeds_box.max_y - seeds_box.min_y + 1);
  if (seeds == 0) return false;  // R was nothing but the leaving cells
  next_generation();
  queue_.clear();
  visited_[first_seed] = generation_;
  queue_.push_back(static_cast<std::uint32_t>(first_seed));
  std::size_t reached = 0;
  for (std::size_t head = 0; head < queue_.size(); ++head) {
    const std::uint32_t i = queue_[head];
    const CellIndex c = cell_of_index(i);
    if (seeds_box.contains(c) && beside_leaving_cell(grid, c) && ++reached == seeds) break;
    for (int d = 0; d < 4; ++d) {
      const CellIndex n{c.x + kDx4[d], c.y + kDy4[d]};
      if (!window.contains(n)) continue;
      const std::size_t ni = index(n);
      if (visited_[ni] == generation_ || !in_region_after(grid, ni)) continue;
      visited_[ni] = generation_;
      if (!queue_.push_back(static_cast<std::uint32_t>(ni))) {
        stats_.split_check_cells += queue_.size();
        return false;
      }
    }
  }
  stats_.split_check_cells += queue_.size();
  return reached == seeds;
}

bool FrontierDetector::begin_update(const OccupancyGrid& grid, CellIndex robot_cell,
                                    CellBox changed, FrontierStatus& status) {
  status = check_geometry(grid);
  if (status != FrontierStatus::ok) return true;
  if (phase_ != Phase::idle) return false;
  stats_ = FrontierStats{};
  if (!detected_) return start_full(grid, robot_cell, FullDetectionReason::first, status);
  if (needs_full_) return start_full(grid, robot_cell, FullDetectionReason::after_capacity, status);
  const double res = grid.resolution_m();
  start_radius_cells_ = static_cast<int>(std::floor(options_.start_search_radius_m / res + 1e-9));
  split_margin_cells_ = static_cast<int>(std::ceil(options_.split_check_margin_m / res - 1e-9));

  CellBox box = changed;
  if (!box.empty()) {
    box.min_x = std::max(box.min_x, 0);
    box.min_y = std::max(box.min_y, 0);
    box.max_x = std::min(box.max_x, width_ - 1);
    box.max_y = std::min(box.max_y, height_ - 1);
    const std::size_t box_cells = static_cast<std::size_t>(box.max_x - box.min_x + 1) *
                                  static_cast<std::size_t>(box.max_y - box.min_y + 1);
    if (box_cells > options_.max_incremental_box_cells)
      return start_full(grid, robot_cell, FullDetectionReason::large_change, status);
  }

  // Cells of R that are no longer free leave it, once R is shown to hold together without them.
  if (!box.empty()) {
    CellBox leaving;
    for (int y = box.min_y; y <= box.max_y; ++y)
      for (int x = box.min_x; x <= box.max_x; ++x)
        if (leaves_region(grid, index({x, y}))) leaving.include(CellIndex{x, y});
    stats_.split_check_cells += static_cast<std::size_t>(box.max_x - box.min_x + 1) *
                                static_cast<std::size_t>(box.max_y - box.min_y + 1);
    if (!leaving.empty()) {
      const CellBox window = leaving.expanded(split_margin_cells_);
      const std::size_t window_cells = static_cast<std::size_t>(window.max_x - window.min_x + 1) *
                                       static_cast<std::size_t>(window.max_y - window.min_y + 1);
      if (window_cells > options_.max_split_check_cells)
        return start_full(grid, robot_cell, FullDetectionReason::split_window, status);
      if (!region_still_connected(grid, leaving))
        return start_full(grid, robot_cell, FullDetectionReason::region_split, status);
      for (int y = leaving.min_y; y <= leaving.max_y; ++y)
        for (int x = leaving.min_x; x <= leaving.max_x; ++x) {
          const std::size_t i = index({x, y});
          if (!leaves_region(grid, i)) continue;
          distance_[i] = -1;
          ++stats_.left_region;
        }
    }
  }

  // R only grows: flood from newly free cells of the box that touch R.
  CellBox grown;
  queue_.clear();
  if (!box.empty()) {
    for (int y = box.min_y; y <= box.max_y; ++y)
      for (int x = box.min_x; x <= box.max_x; ++x) {
        const std::size_t i = index({x, y});
        if (distance_[i] >= 0 || grid.state_at(i) != CellState::free) continue;
        std::int32_t best = -1;
        for (int d = 0; d < 4; ++d) {
          const CellIndex n{x + kDx4[d], y + kDy4[d]};
          if (!contains(n)) continue;
          const std::int32_t dn = distance_[index(n)];
          if (dn >= 0 && (best < 0 || dn < best)) best = dn;
        }
        if (best < 0) continue;
        if (!queue_.push_back(static_cast<std::uint32_t>(i)))
          return start_full(grid, robot_cell, FullDetectionReason::region_queue, status);
        distance_[i] = best + 1;
        grown.include(CellIndex{x, y});
      }
  }
  for (std::size_t head = 0; head < queue_.size(); ++head) {
    // More new cells than the queue holds: the full search decides (and reports capacity).
    if (!expand_region(grid, queue_[head], &grown))
      return start_full(grid, robot_cell, FullDetectionReason::region_queue, status);
  }
  stats_.outer_cells = queue_.size();

  CellIndex start;
  if (!find_start(grid, robot_cell, start) || distance_[index(start)] < 0)
    return start_full(grid, robot_cell, FullDetectionReason::start_outside, status);
  start_ = start;

  CellBox affected = box;
  affected.include(grown);
  if (affected.empty()) {
    status = finish(FrontierStatus::ok);
    return true;
  }
  // Frontier status can change within one cell of the changes; merging within two.
  CellBox reach = affected.expanded(2);
  reach.min_x = std::max(reach.min_x, 0);
  reach.min_y = std::max(reach.min_y, 0);
  reach.max_x = std::min(reach.max_x, width_ - 1);
  reach.max_y = std::min(reach.max_y, height_ - 1);

  // Keep frontiers clear of the affected region, drop the others.
  spare_pool_.clear();
  spare_frontiers_.clear();
  for (const Frontier& f : frontiers_) {
    bool touched = false;
    if (boxes_overlap(f.bounds, reach)) {
      for (std::uint32_t k = 0; k < f.cell_count && !touched; ++k)
        touched = reach.contains(pool_[f.first_cell + k]);
    }
    if (touched) {
      for (std::uint32_t k = 0; k < f.cell_count; ++k)
        label_[index(pool_[f.first_cell + k])] = kNoFrontier;
      continue;
    }
    Frontier kept = f;
    kept.first_cell = static_cast<std::uint32_t>(spare_pool_.size());
    for (std::uint32_t k = 0; k < f.cell_count; ++k) spare_pool_.push_back(pool_[f.first_cell + k]);
    spare_frontiers_.push_back(kept);
  }
  stats_.kept_frontiers = spare_frontiers_.size();

  next_generation();
  FrontierStatus grown_status = FrontierStatus::ok;
  const auto try_seed = [&](std::size_t i) {
    if (visited_[i] == generation_ || label_[i] != kNoFrontier) return;
    if (!is_frontier_cell(grid, i)) return;
    Frontier f;
    const GrowResult r = grow(grid, i, spare_pool_, f);
    if (r == GrowResult::capacity) {
      grown_status = FrontierStatus::cell_capacity;
    } else if (r == GrowResult::grown && !spare_frontiers_.push_back(f)) {
      spare_pool_.resize(f.first_cell);
      grown_status = FrontierStatus::frontier_capacity;
    }
  };
  for (int y = reach.min_y; y <= reach.max_y && grown_status == FrontierStatus::ok; ++y)
    for (int x = reach.min_x; x <= reach.max_x && grown_status == FrontierStatus::ok; ++x)
      try_seed(index({x, y}));
  // Cells of dropped frontiers outside the region (they were unlabelled above).
  for (const Frontier& f : frontiers_) {
    if (grown_status != FrontierStatus::ok) break;
    if (label_[index(pool_[f.first_cell])] != kNoFrontier) continue;
    for (std::uint32_t k = 0; k < f.cell_count && grown_status == FrontierStatus::ok; ++k)
      try_seed(index(pool_[f.first_cell + k]));
  }
  std::swap(pool_, spare_pool_);
  std::swap(frontiers_, spare_frontiers_);
  status = finish(grown_status);
  return true;
}

}  // namespace sae::algos
