#include "algos/geometry/convex_hull.hpp"

#include <cmath>
#include <utility>

#include "algos/geometry/orientation.hpp"
#include "hal/support/enum_name.hpp"

namespace sae::algos {

namespace {

bool lexicographic_less(const Point2& a, const Point2& b) {
  return a.x < b.x || (a.x == b.x && a.y < b.y);
}

bool same_point(const Point2& a, const Point2& b) { return a.x == b.x && a.y == b.y; }

// Strictly right of from->to: the outside of a counter-clockwise hull edge.
bool right_of(const Point2& from, const Point2& to, const Point2& p) {
  return orientation_sign(from, to, p) < 0;
}

}  // namespace

const char* to_string(HullOutcome outcome) {
  return enum_name(outcome, {"ok", "not_reserved", "too_many_points", "invalid_point"});
}

Status ConvexHullOptions::validate() const {
  ValidationReport report("ConvexHullOptions");
  report.require_range("max_points", static_cast<double>(max_points), 1, 16777216, "points");
  report.require_range("max_abs_coordinate_m", max_abs_coordinate_m, kMinExactMagnitude,
                       kMaxExactMagnitude, "m");
  return report.status();
}

std::size_t ConvexHull::bytes_required(const ConvexHullOptions& options) {
  // The chain briefly holds the leftmost point twice (start and end of the tour).
  return FixedVector<std::uint32_t>::bytes_for(options.max_points) * 2 +
         FixedVector<std::uint32_t>::bytes_for(options.max_points + 1) +
         FixedVector<Segment>::bytes_for(options.max_points + 2) +
         FixedVector<Point2>::bytes_for(options.max_points);
}

Status ConvexHull::reserve(const ConvexHullOptions& options) {
  const Status status = options.validate();
  if (!status) return status;
  options_ = options;
  work_.reserve_capacity(options.max_points);
  stack_.reserve_capacity(options.max_points + 2);
  chain_.reserve_capacity(options.max_points + 1);
  indices_.reserve_capacity(options.max_points);
  vertices_.reserve_capacity(options.max_points);
  reserved_ = true;
  return Status::ok();
}

bool ConvexHull::valid_point(const Point2& p) const {
  return in_exact_range(p.x) && in_exact_range(p.y) &&
         std::fabs(p.x) <= options_.max_abs_coordinate_m &&
         std::fabs(p.y) <= options_.max_abs_coordinate_m;
}

HullOutcome ConvexHull::compute(const Point2* points, std::size_t count) {
  work_.clear();
  stack_.clear();
  chain_.clear();
  indices_.clear();
  vertices_.clear();
  if (!reserved_) return HullOutcome::not_reserved;
  if (count > options_.max_points) return HullOutcome::too_many_points;
  for (std::size_t i = 0; i < count; ++i) {
    if (!valid_point(points[i])) {
      invalid_point_index_ = i;
      return HullOutcome::invalid_point;
    }
  }
  if (count == 0) return HullOutcome::ok;

  // The lexicographic extremes are always strict hull corners; strict comparisons keep the
  // smallest index among duplicates.
  std::uint32_t leftmost = 0, rightmost = 0;
  for (std::uint32_t i = 1; i < count; ++i) {
    if (lexicographic_less(points[i], points[leftmost])) leftmost = i;
    if (lexicographic_less(points[rightmost], points[i])) rightmost = i;
  }
  if (same_point(points[leftmost], points[rightmost])) {
    indices_.push_back(leftmost);
    vertices_.push_back(points[leftmost]);
    return HullOutcome::ok;
  }

  // Below leftmost->rightmost at the front of work_, above it at the back; points on the line
  // (including duplicates of the extremes) are never vertices and are dropped.
  work_.resize(count);
  std::size_t below_end = 0, above_begin = count;
  for (std::uint32_t i = 0; i < count; ++i) {
    const int side = orientation_sign(points[leftmost], points[rightmost], points[i]);
    if (side < 0) work_[below_end++] = i;
    if (side > 0) work_[--above_begin] = i;
  }
  // LIFO: the lower chain (leftmost->rightmost) is walked first, then the upper one back.
  stack_.push_back({rightmost, leftmost, static_cast<std::uint32_t>(above_begin),
                    static_cast<std::uint32_t>(count)});
  stack_.push_back({leftmost, rightmost, 0, static_cast<std::uint32_t>(below_end)});
  chain_.push_back(leftmost);

  while (!stack_.empty()) {
    const Segment segment = stack_.back();
    stack_.pop_back();
    const Point2& from = points[segment.from];
    const Point2& to = points[segment.to];
    if (segment.begin == segment.end) {
      chain_.push_back(segment.to);
      continue;
    }
    // Farthest point right of from->to (farthest left of to->from). Among equally far points,
    // which lie on one line parallel to the segment, the lexicographically smallest is an end of
    // that run, hence a strict corner; then the smallest index among duplicates.
    std::uint32_t farthest = work_[segment.begin];
    for (std::uint32_t k = segment.begin + 1; k < segment.end; ++k) {
      const std::uint32_t candidate = work_[k];
      const int order = compare_left_distance(to, from, points[candidate], points[farthest]);
      if (order > 0 || (order == 0 && (lexicographic_less(points[candidate], points[farthest]) ||
                                       (same_point(points[candidate], points[farthest]) &&
                                        candidate < farthest)))) {
        farthest = candidate;
      }
    }
    const Point2& apex = points[farthest];
    // Outside from->apex to the front, then outside apex->to; the rest lies in the triangle
    // (or on its sides) and is dropped. No point is outside both: it would be farther than apex.
    std::uint32_t first_end = segment.begin;
    for (std::uint32_t k = segment.begin; k < segment.end; ++k) {
      if (right_of(from, apex, points[work_[k]])) std::swap(work_[first_end++], work_[k]);
    }
    std::uint32_t second_end = first_end;
    for (std::uint32_t k = first_end; k < segment.end; ++k) {
      if (right_of(apex, to, points[work_[k]])) std::swap(work_[second_end++], work_[k]);
    }
    // Capacity: the stack holds at most the pending right siblings along one root-to-leaf path
    // plus the two chains, and every level removes an apex: at most max_points + 2 entries.
    stack_.push_back({farthest, segment.to, first_end, second_end});
    stack_.push_back({segment.from, farthest, segment.begin, first_end});
  }
  chain_.pop_back();  // the upper chain ends back at the leftmost point

  // Rotate to start from the lowest (then leftmost) corner; corners are distinct points.
  std::size_t start = 0;
  for (std::size_t i = 1; i < chain_.size(); ++i) {
    const Point2& p = points[chain_[i]];
    const Point2& best = points[chain_[start]];
    if (p.y < best.y || (p.y == best.y && p.x < best.x)) start = i;
  }
  for (std::size_t i = 0; i < chain_.size(); ++i) {
    const std::uint32_t index = chain_[(start + i) % chain_.size()];
    indices_.push_back(index);
    vertices_.push_back(points[index]);
  }
  return HullOutcome::ok;
}

}  // namespace sae::algos
