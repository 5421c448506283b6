#include "fsm/planners/ggs_planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "hal/support/enum_name.hpp"

namespace sae::fsm {

using algos::CellIndex;
using algos::Costmap;

const char* to_string(GgsOutcome outcome) {
  return enum_name(outcome, {"planned", "running", "not_reserved", "no_keyframes", "hull_failed",
                             "robot_outside", "no_reachable_vertex"});
}

const char* to_string(GgsVertexStatus status) {
  return enum_name(status, {"kept", "skipped_close", "unreachable", "capacity"});
}

std::size_t ReachableCells::bytes_required(std::size_t cell_count, std::size_t queue_cells) {
  return FixedVector<std::uint8_t>::bytes_for((cell_count + 7) / 8) +
         FixedVector<std::uint32_t>::bytes_for(std::min(cell_count, queue_cells));
}

Status ReachableCells::reserve(std::size_t cell_count, std::size_t queue_cells) {
  if (cell_count == 0) return Status::error("reachable cells: cell_count must be > 0");
  if (queue_cells == 0) return Status::error("reachable cells: queue_cells must be > 0");
  capacity_ = cell_count;
  visited_.reserve_capacity((cell_count + 7) / 8);
  visited_.resize((cell_count + 7) / 8, 0u);
  queue_.reserve_capacity(std::min(cell_count, queue_cells));
  queue_.resize(std::min(cell_count, queue_cells), 0u);
  costmap_ = nullptr;
  return Status::ok();
}

ReachableCells::FloodResult ReachableCells::flood(const Costmap& costmap, CellIndex start,
                                                  std::uint64_t& work_units) {
  const FloodResult result = begin_flood(costmap, start, work_units);
  if (result != FloodResult::flooded) return result;
  step_flood(std::numeric_limits<std::size_t>::max(), work_units);
  return result_;
}

ReachableCells::FloodResult ReachableCells::begin_flood(const Costmap& costmap, CellIndex start,
                                                        std::uint64_t& work_units) {
  costmap_ = nullptr;
  flooding_ = nullptr;
  reachable_count_ = 0;
  head_ = 0;
  count_ = 0;
  result_ = FloodResult::not_reserved;
  if (capacity_ == 0) return result_;
  result_ = FloodResult::size_mismatch;
  if (costmap.cell_count() != capacity_) return result_;
  result_ = FloodResult::start_outside;
  if (!costmap.contains(start)) return result_;
  for (std::uint8_t& bits : visited_) bits = 0;
  work_units += visited_.size();
  const auto i = static_cast<std::uint32_t>(costmap.index(start));
  visited_[i >> 3] = static_cast<std::uint8_t>(visited_[i >> 3] | (1u << (i & 7u)));
  queue_[0] = i;
  count_ = 1;
  if (!costmap.lethal(start)) ++reachable_count_;
  flooding_ = &costmap;
  result_ = FloodResult::flooded;
  return result_;
}

bool ReachableCells::step_flood(std::size_t max_cells, std::uint64_t& work_units) {
  if (flooding_ == nullptr) return true;
  const Costmap& costmap = *flooding_;
  static const int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static const int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  // The FIFO ring: entries [head_, head_ + count_) modulo its size.
  const std::size_t ring = queue_.size();
  for (std::size_t done = 0; count_ > 0 && done < max_cells; ++done) {
    const CellIndex c = costmap.cell_of_index(queue_[head_]);
    head_ = head_ + 1 == ring ? 0 : head_ + 1;
    --count_;
    ++work_units;
    for (int d = 0; d < 8; ++d) {
      const CellIndex n{c.x + kDx[d], c.y + kDy[d]};
      if (costmap.lethal(n)) continue;
      if (d >= 4 && (costmap.lethal({c.x + kDx[d], c.y}) || costmap.lethal({c.x, c.y + kDy[d]})))
        continue;
      const auto i = static_cast<std::uint32_t>(costmap.index(n));
      if ((visited_[i >> 3] >> (i & 7u)) & 1u) continue;
      if (count_ == ring) {
        // The wavefront outgrew the ring: nothing reads as reachable.
        reachable_count_ = 0;
        flooding_ = nullptr;
        result_ = FloodResult::queue_full;
        return true;
      }
      visited_[i >> 3] = static_cast<std::uint8_t>(visited_[i >> 3] | (1u << (i & 7u)));
      const std::size_t tail = head_ + count_;
      queue_[tail >= ring ? tail - ring : tail] = i;
      ++count_;
      ++reachable_count_;
    }
  }
  if (count_ > 0) return false;
  costmap_ = flooding_;
  flooding_ = nullptr;
  return true;
}

bool ReachableCells::reachable(CellIndex c) const {
  if (costmap_ == nullptr || !costmap_->contains(c)) return false;
  const std::size_t i = costmap_->index(c);
  return ((visited_[i >> 3] >> (i & 7u)) & 1u) != 0 && !costmap_->lethal(c);
}

bool ReachableCells::nearest(Point2 p, double radius_m, CellIndex& out, std::uint64_t& work_units,
                             std::uint8_t max_cost) const {
  if (costmap_ == nullptr || !std::isfinite(p.x) || !std::isfinite(p.y)) return false;
  const double res = costmap_->resolution_m();
  const CellIndex centre = costmap_->cell_at(p);
  const int r = static_cast<int>(std::ceil(radius_m / res)) + 1;
  bool found = false;
  double best = 0.0;
  for (int y = centre.y - r; y <= centre.y + r; ++y)
    for (int x = centre.x - r; x <= centre.x + r; ++x) {
      const CellIndex c{x, y};
      ++work_units;
      if (!reachable(c) || costmap_->cost(c) > max_cost) continue;
      const double d = distance(costmap_->center_of(c), p);
      if (d > radius_m + 0.5 * res * std::sqrt(2.0)) continue;
      if (!found || d < best) {
        found = true;
        best = d;
        out = c;
      }
    }
  return found;
}

Status GgsOptions::validate() const {
  ValidationReport r("ggs planner");
  r.require_range("vertex_skip_distance_m", vertex_skip_distance_m, 0.0, 100.0, "m");
  r.require_range("snap_radius_m", snap_radius_m, 0.0, 20.0, "m");
  r.require(preferred_max_penalty <= algos::Costmap::kMaxPenalty,
            "preferred_max_penalty must be within [0, 254] costmap penalty units");
  r.require(max_points >= 1 && max_points <= 16777216, "max_points must be within [1, 16777216]");
  r.require(max_vertices >= 1 && max_vertices <= 65536, "max_vertices must be within [1, 65536]");
  return r.status();
}

std::size_t GgsPlanner::bytes_required(const GgsOptions& o, std::size_t cell_count) {
  algos::ConvexHullOptions h;
  h.max_points = o.max_points;
  return algos::ConvexHull::bytes_required(h) + ReachableCells::bytes_required(cell_count) +
         FixedVector<Point2>::bytes_for(o.max_points) +
         FixedVector<std::uint32_t>::bytes_for(o.max_points) +
         FixedVector<GgsVertex>::bytes_for(o.max_vertices) +
         FixedVector<std::uint32_t>::bytes_for(o.max_vertices) +
         FixedVector<Point2>::bytes_for(2 * o.max_vertices + 1);
}

Status GgsPlanner::reserve(const GgsOptions& o, std::size_t cell_count) {
  Status s = o.validate();
  if (!s) return s;
  options_ = o;
  algos::ConvexHullOptions h;
  h.max_points = o.max_points;
  s = hull_.reserve(h);
  if (!s) return s.with_context("ggs planner");
  s = reachable_.reserve(cell_count);
  if (!s) return s.with_context("ggs planner");
  points_.reserve_capacity(o.max_points);
  point_keyframe_.reserve_capacity(o.max_points);
  vertices_.reserve_capacity(o.max_vertices);
  kept_.reserve_capacity(o.max_vertices);
  route_.reserve_capacity(2 * o.max_vertices + 1);
  reserved_ = true;
  return Status::ok();
}

GgsOutcome GgsPlanner::plan(const Costmap& costmap, const FixedVector<SnapshotKeyframe>& keyframes,
                            Point2 robot, std::uint64_t& work_units) {
  GgsOutcome outcome = begin(costmap, keyframes, robot, work_units);
  while (outcome == GgsOutcome::running)
    outcome = step(std::numeric_limits<std::size_t>::max(), work_units);
  return outcome;
}

GgsOutcome GgsPlanner::begin(const Costmap& costmap, const FixedVector<SnapshotKeyframe>& keyframes,
                             Point2 robot, std::uint64_t& work_units) {
  stage_ = Stage::idle;
  vertices_.clear();
  kept_.clear();
  route_.clear();
  clockwise_points_ = 0;
  keyframes_truncated_ = 0;
  if (!reserved_) return GgsOutcome::not_reserved;

  points_.clear();
  point_keyframe_.clear();
  for (std::size_t i = 0; i < keyframes.size(); ++i) {
    const Pose2& p = keyframes[i].pose;
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || std::fabs(p.x) > 1e6 || std::fabs(p.y) > 1e6)
      continue;
    if (!points_.push_back(p.position())) {
      ++keyframes_truncated_;
      continue;
    }
    point_keyframe_.push_back(static_cast<std::uint32_t>(i));
  }
  work_units += keyframes.size();
  if (points_.empty()) return GgsOutcome::no_keyframes;
  if (hull_.compute(points_) != algos::HullOutcome::ok) return GgsOutcome::hull_failed;
  work_units += points_.size();

  if (reachable_.begin_flood(costmap, costmap.cell_at(robot), work_units) !=
      ReachableCells::FloodResult::flooded)
    return GgsOutcome::robot_outside;
  costmap_ = &costmap;
  robot_ = robot;
  next_vertex_ = 0;
  any_reachable_ = false;
  start_vertex_ = 0;
  start_distance_m_ = 0.0;
  stage_ = Stage::flooding;
  return GgsOutcome::running;
}

GgsOutcome GgsPlanner::step(std::size_t max_cells, std::uint64_t& work_units) {
  if (stage_ == Stage::flooding) {
    if (!reachable_.step_flood(max_cells, work_units)) return GgsOutcome::running;
    if (reachable_.flood_result() != ReachableCells::FloodResult::flooded) {
      stage_ = Stage::idle;
      return GgsOutcome::robot_outside;  // as any failed flood (queue_full: see ReachableCells)
    }
    stage_ = Stage::mapping;
    return GgsOutcome::running;
  }
  if (stage_ != Stage::mapping) return GgsOutcome::not_reserved;
  // Map each vertex (counter-clockwise order) to its reachable goal.
  const std::uint64_t before = work_units;
  while (next_vertex_ < hull_.size() && !vertices_.full() && work_units - before < max_cells) {
    const std::size_t i = next_vertex_++;
    GgsVertex v;
    v.hull_point = hull_.vertex(i);
    v.keyframe_index = point_keyframe_[hull_.index(i)];
    CellIndex cell;
    // Prefer a cell with some clearance (the goal is driven to and from); else any reachable one.
    if (reachable_.nearest(v.hull_point, options_.snap_radius_m, cell, work_units,
                           options_.preferred_max_penalty) ||
        reachable_.nearest(v.hull_point, options_.snap_radius_m, cell, work_units)) {
      v.goal = costmap_->center_of(cell);
      v.status = GgsVertexStatus::kept;  // provisional: the skip pass below decides
      const double d = distance(v.goal, robot_);
      if (!any_reachable_ || d < start_distance_m_) {
        any_reachable_ = true;
        start_vertex_ = vertices_.size();
        start_distance_m_ = d;
      }
    } else {
      v.goal = v.hull_point;
      v.status = GgsVertexStatus::unreachable;
    }
    vertices_.push_back(v);
  }
  // Vertices beyond max_vertices are not considered.
  if (next_vertex_ < hull_.size() && !vertices_.full()) return GgsOutcome::running;
  stage_ = Stage::idle;
  if (!any_reachable_) return GgsOutcome::no_reachable_vertex;
  return finish_route();
}

GgsOutcome GgsPlanner::finish_route() {
  const std::size_t start = start_vertex_;
  // Clockwise from the start vertex: decreasing counter-clockwise index.
  const std::size_t n = vertices_.size();
  for (std::size_t step = 0; step < n; ++step) {
    const std::size_t i = (start + n - step) % n;
    GgsVertex& v = vertices_[i];
    if (v.status != GgsVertexStatus::kept) continue;
    bool close = false;
    for (std::uint32_t k : kept_)
      close = close || distance(vertices_[k].goal, v.goal) < options_.vertex_skip_distance_m;
    if (close) {
      v.status = GgsVertexStatus::skipped_close;
      continue;
    }
    kept_.push_back(static_cast<std::uint32_t>(i));
  }

  const std::size_t m = kept_.size();
  for (std::size_t k = 0; k < m; ++k) route_.push_back(vertices_[kept_[k]].goal);
  if (m == 2) {
    route_.push_back(vertices_[kept_[0]].goal);
    clockwise_points_ = 2;
  } else if (m >= 3) {
    route_.push_back(vertices_[kept_[0]].goal);
    clockwise_points_ = m + 1;
    for (std::size_t k = m - 1; k >= 1; --k) route_.push_back(vertices_[kept_[k]].goal);
    route_.push_back(vertices_[kept_[0]].goal);
  } else {
    clockwise_points_ = 1;
  }
  return GgsOutcome::planned;
}

}  // namespace sae::fsm
