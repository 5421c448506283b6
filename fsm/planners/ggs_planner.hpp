#pragma once
// Global graph stabilisation (paper III.D): QuickHull over the snapshot's keyframe positions; each
// hull vertex mapped to the nearest reachable non-lethal costmap cell (within ggs_snap_radius_m);
// vertices closer than ggs_vertex_skip_distance_m to an already-kept vertex skipped; a route that
// starts at the kept vertex nearest the robot, tours the kept vertices clockwise back to the start,
// then anticlockwise back to the start, so every hull edge is driven in both directions.
//   n kept:  route
//   0        (empty)
//   1        k0
//   2        k0 k1 k0
//   n >= 3   k0 k1 .. k(n-1) k0 | k(n-1) .. k1 k0      (clockwise part | anticlockwise part)
// The mission drives each route point with an A* follow_path leg.
#include <cstddef>
#include <cstdint>

#include "algos/geometry/convex_hull.hpp"
#include "algos/planning/costmap.hpp"
#include "fsm/planners/world_snapshot.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/status.hpp"

namespace sae::fsm {

// Cells reachable from a start cell over non-lethal cells (8-connected, no corner cutting: the
// GridPlanner's rule), and nearest-reachable-cell queries. A lethal start cell is accepted (the
// robot may stand in the inflated band) but never reported reachable itself.
class ReachableCells {
 public:
  // queue_full: the flood's wavefront outgrew the queue; no cell reads as reachable.
  enum class FloodResult : std::uint8_t {
    flooded,
    start_outside,
    not_reserved,
    size_mismatch,
    queue_full
  };
  // The flood's FIFO is a ring: it holds the wavefront, not the region. 32 768 cells are 1.6 km
  // of wavefront at 5 cm (an open 40 m x 40 m floor peaks near 0.3 km), so a home never fills
  // it; it costs 128 KB instead of 4 bytes per cell (2.6 MB on the default grid).
  static constexpr std::size_t kDefaultQueueCells = 32768;

  static std::size_t bytes_required(std::size_t cell_count,
                                    std::size_t queue_cells = kDefaultQueueCells);
  Status reserve(std::size_t cell_count, std::size_t queue_cells = kDefaultQueueCells);
  // Work: one unit per cell visited.
  FloodResult flood(const algos::Costmap& costmap, algos::CellIndex start,
                    std::uint64_t& work_units);
  // The same flood sliced: begin_flood() (flooded: started) then step_flood() visits at most
  // `max_cells` cells per call and returns true once it has ended; flood_result() then says how
  // (flooded or queue_full). The costmap must stay unchanged until then; no cell reads as
  // reachable before the end.
  FloodResult begin_flood(const algos::Costmap& costmap, algos::CellIndex start,
                          std::uint64_t& work_units);
  bool step_flood(std::size_t max_cells, std::uint64_t& work_units);
  FloodResult flood_result() const { return result_; }
  bool reachable(algos::CellIndex c) const;
  // The reachable cell whose centre is nearest to `p` within radius_m (ties: lower row, then
  // lower column). False when there is none.
  // Only cells whose costmap value is at most max_cost count (default: any non-lethal cell).
  bool nearest(Point2 p, double radius_m, algos::CellIndex& out, std::uint64_t& work_units,
               std::uint8_t max_cost = algos::Costmap::kMaxPenalty) const;
  std::size_t reachable_count() const { return reachable_count_; }

 private:
  const algos::Costmap* costmap_ = nullptr;
  std::size_t capacity_ = 0;
  FixedVector<std::uint8_t> visited_;  // one bit per cell
  FixedVector<std::uint32_t> queue_;   // ring, min(cell_count, queue_cells) entries
  // The flood in progress: its costmap, and the ring's entries [head_, head_ + count_).
  const algos::Costmap* flooding_ = nullptr;
  std::size_t head_ = 0, count_ = 0;
  FloodResult result_ = FloodResult::not_reserved;
  std::size_t reachable_count_ = 0;
};

struct GgsOptions {
  double vertex_skip_distance_m = 1.0;
  double snap_radius_m = 1.5;
  // A vertex maps to the nearest reachable cell whose costmap penalty is at most this (32 of the
  // 64 at the lethal edge: half the gradient band of clearance), else to the nearest reachable.
  std::uint8_t preferred_max_penalty = 32;
  std::size_t max_points = 8192;   // keyframes given to the hull
  std::size_t max_vertices = 256;  // hull vertices considered (the rest: status capacity)

  Status validate() const;
};

enum class GgsOutcome : std::uint8_t {
  planned,  // route() holds at least one point
  running,  // a sliced plan: call step() again
  not_reserved,
  no_keyframes,         // no finite keyframe position
  hull_failed,          // QuickHull refused the input
  robot_outside,        // the robot cell is outside the costmap
  no_reachable_vertex,  // no hull vertex maps to a reachable cell
};
const char* to_string(GgsOutcome outcome);

enum class GgsVertexStatus : std::uint8_t { kept, skipped_close, unreachable, capacity };
const char* to_string(GgsVertexStatus status);

struct GgsVertex {
  Point2 hull_point;                 // the keyframe position on the hull
  Point2 goal;                       // centre of the reachable cell it maps to
  std::uint32_t keyframe_index = 0;  // into the snapshot's keyframe list
  GgsVertexStatus status = GgsVertexStatus::unreachable;
};

class GgsPlanner {
 public:
  static std::size_t bytes_required(const GgsOptions& options, std::size_t cell_count);
  Status reserve(const GgsOptions& options, std::size_t cell_count);

  // `costmap` must be built from the snapshot grid. Work units are added.
  GgsOutcome plan(const algos::Costmap& costmap, const FixedVector<SnapshotKeyframe>& keyframes,
                  Point2 robot, std::uint64_t& work_units);
  // plan() sliced, as the mission runs it: begin() takes the keyframe positions and computes the
  // hull (O(k log k) for k keyframes, one slice), then each step() does at most about `max_cells`
  // cells of work: the flood of the reachable cells, then the hull vertices' goals (a whole
  // vertex per step at least), then the route. Both return running until the outcome is known.
  // The costmap must stay unchanged until then.
  GgsOutcome begin(const algos::Costmap& costmap, const FixedVector<SnapshotKeyframe>& keyframes,
                   Point2 robot, std::uint64_t& work_units);
  GgsOutcome step(std::size_t max_cells, std::uint64_t& work_units);
  bool planning() const { return stage_ != Stage::idle; }
  void abandon() { stage_ = Stage::idle; }

  // Hull vertices counter-clockwise from the lowest, with what became of each.
  const FixedVector<GgsVertex>& vertices() const { return vertices_; }
  // Indices into vertices(): the kept ones in clockwise order from the start vertex.
  const FixedVector<std::uint32_t>& kept() const { return kept_; }
  const FixedVector<Point2>& route() const { return route_; }
  // route()[0 .. clockwise_points()) is the clockwise part; the rest is anticlockwise.
  std::size_t clockwise_points() const { return clockwise_points_; }
  std::size_t keyframes_truncated() const { return keyframes_truncated_; }
  const ReachableCells& reachable() const { return reachable_; }
  ReachableCells& reachable() { return reachable_; }

 private:
  GgsOptions options_;
  bool reserved_ = false;
  algos::ConvexHull hull_;
  ReachableCells reachable_;
  FixedVector<Point2> points_;
  FixedVector<std::uint32_t> point_keyframe_;
  FixedVector<GgsVertex> vertices_;
  FixedVector<std::uint32_t> kept_;
  FixedVector<Point2> route_;
  std::size_t clockwise_points_ = 0;
  std::size_t keyframes_truncated_ = 0;
  // The sliced plan in progress.
  enum class Stage : std::uint8_t { idle, flooding, mapping };
  GgsOutcome finish_route();
  Stage stage_ = Stage::idle;
  const algos::Costmap* costmap_ = nullptr;
  Point2 robot_;
  std::size_t next_vertex_ = 0;  // the next hull vertex to map to its goal
  bool any_reachable_ = false;
  std::size_t start_vertex_ = 0;  // index into vertices_ of the kept vertex nearest the robot
  double start_distance_m_ = 0.0;
};

}  // namespace sae::fsm
