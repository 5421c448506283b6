#pragma once
// 2D convex hull by QuickHull (Barber, Dobkin, Huhdanpaa 1996) over keyframe positions.
//
// Output: the hull's vertices counter-clockwise, starting from the lowest point (smallest y, then
// smallest x). Only strict corners are reported: points on an edge between two corners are not
// vertices. Degenerate inputs: no points -> no vertices; all points equal -> one vertex; all
// points collinear -> the two extreme points. Among duplicate input points the smallest input
// index is reported.
//
// Robustness: every side-of-line and farthest-point decision is exact (algos/geometry/
// orientation.hpp), so the result is the exact hull of the given doubles. Consequence: points that
// are collinear only up to rounding (0.1 * k steps) are not collinear to the hull and may appear
// as corners of a very thin hull.
//
// Determinism and memory: no randomisation, ties broken by coordinates then input index;
// reserve() sizes all working storage, compute() never allocates. The recursion of QuickHull runs
// on an explicit stack of max_points + 2 segments (each level of the recursion consumes at least
// one input point as a hull vertex).
#include <cstddef>
#include <cstdint>

#include "hal/support/fixed_vector.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct ConvexHullOptions {
  // Largest number of input points one compute() call accepts.
  std::size_t max_points = 4096;  // points, 1..16777216
  // Inputs with |x| or |y| above this are refused (exactness needs bounded magnitudes).
  double max_abs_coordinate_m = 1e6;  // metres, > 0 and <= 1e100

  Status validate() const;
};

enum class HullOutcome : std::uint8_t {
  ok,
  not_reserved,     // reserve() has not succeeded
  too_many_points,  // count > max_points; nothing computed
  invalid_point,    // NaN/inf, |coordinate| > max_abs_coordinate_m, or nonzero below 1e-100 m
};
const char* to_string(HullOutcome outcome);

class ConvexHull {
 public:
  static std::size_t bytes_required(const ConvexHullOptions& options);
  // Start-up: validates the options and reserves every buffer.
  Status reserve(const ConvexHullOptions& options);

  // Computes the hull of points[0..count). On any outcome other than ok the hull is empty.
  HullOutcome compute(const Point2* points, std::size_t count);
  HullOutcome compute(const FixedVector<Point2>& points) {
    return compute(points.data(), points.size());
  }

  // Counter-clockwise vertices, vertex 0 the lowest (then leftmost).
  std::size_t size() const { return indices_.size(); }
  bool empty() const { return indices_.empty(); }
  // Input index of the i-th counter-clockwise vertex.
  std::uint32_t index(std::size_t i) const { return indices_[i]; }
  const Point2& vertex(std::size_t i) const { return vertices_[i]; }
  // The same hull clockwise from the same start vertex (GGS tours the hull both ways).
  std::uint32_t clockwise_index(std::size_t i) const { return indices_[clockwise_slot(i)]; }
  const Point2& clockwise_vertex(std::size_t i) const { return vertices_[clockwise_slot(i)]; }
  // For HullOutcome::invalid_point: the first offending input index.
  std::size_t invalid_point_index() const { return invalid_point_index_; }

 private:
  struct Segment {
    std::uint32_t from;   // input index of the segment start (a hull vertex)
    std::uint32_t to;     // input index of the segment end (a hull vertex)
    std::uint32_t begin;  // [begin, end) of work_: the points strictly right of from->to
    std::uint32_t end;
  };
  std::size_t clockwise_slot(std::size_t i) const { return i == 0 ? 0 : indices_.size() - i; }
  bool valid_point(const Point2& p) const;

  ConvexHullOptions options_;
  bool reserved_ = false;
  FixedVector<std::uint32_t> work_;     // candidate indices, partitioned in place
  FixedVector<Segment> stack_;          // the explicit QuickHull recursion
  FixedVector<std::uint32_t> chain_;    // vertices in discovery order (from the leftmost)
  FixedVector<std::uint32_t> indices_;  // output, counter-clockwise from the lowest
  FixedVector<Point2> vertices_;        // output coordinates
  std::size_t invalid_point_index_ = 0;
};

}  // namespace sae::algos
