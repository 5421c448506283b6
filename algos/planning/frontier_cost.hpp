#pragma once
// Frontier viewpoint cost and greedy selection, after the paper's Eq. 1:
//   C(V; R, G) = L(R, V) + beta * A(R, V) + zeta * I(V != G)
//  - L: geometric length (metres) of the minimum-cost costmap path from the robot cell to the
//    viewpoint cell. All viewpoints are costed with ONE Dijkstra distance field from the robot
//    (GridPlanner::begin_distance_field), bounded by max_expansions, stopped as soon as every
//    viewpoint cell is settled: one search instead of one A* per viewpoint.
//  - A: turning in the robot frame, radians:
//      |wrap(h_first - robot_yaw)| + |wrap(viewpoint_yaw - h_last)|
//    h_first = direction from the robot position to the first path cell at least
//    heading_lookahead_m (straight-line) from the robot (the last cell if none);
//    h_last = direction from the last path cell at least heading_lookahead_m from the viewpoint
//    (the robot position if none) to the viewpoint. A viewpoint closer than one lookahead reduces
//    to |wrap(viewpoint_yaw - robot_yaw)| when both headings degenerate (path of one cell).
//    (explore_lite compared absolute coordinates with swapped axes: field notes, item 4.)
//  - I: 0 if the viewpoint matches the previous goal G (its viewpoint position or its frontier
//    centroid within goal_match_tolerance_m of G's), else 1.
// Ties are broken by the lower frontier index (WFD order: nearest first).
#include <cstddef>
#include <cstdint>

#include "algos/planning/astar.hpp"
#include "algos/planning/blacklist.hpp"
#include "algos/planning/costmap.hpp"
#include "algos/planning/frontier_detector.hpp"
#include "algos/planning/viewpoint.hpp"
#include "hal/support/fixed_vector.hpp"
#include "hal/support/pose2.hpp"
#include "hal/support/status.hpp"

namespace sae::algos {

struct FrontierCostOptions {
  double beta_m_per_rad = 0.5;           // metres of path worth one radian of turning
  double zeta_m = 1.0;                   // metres a goal switch must save
  double goal_match_tolerance_m = 0.5;   // previous-goal identity tolerance
  double heading_lookahead_m = 0.4;      // see A above
  std::size_t max_expansions = 1000000;  // Dijkstra work per select() call
  std::size_t max_path_cells = 8192;     // path extraction scratch

  Status validate() const;
};

struct PreviousGoal {
  bool valid = false;
  Point2 viewpoint;
  Point2 frontier_centroid;
};

enum class CandidateOutcome : std::uint8_t {
  selectable,
  no_viewpoint,  // the frontier has no valid viewpoint
  blacklisted,
  no_path,           // Dijkstra finished without reaching the viewpoint
  capacity_reached,  // search or path capacity ran out before the viewpoint was settled
};
const char* to_string(CandidateOutcome outcome);

enum class SelectionOutcome : std::uint8_t {
  selected,
  no_frontier,         // no viewpoints given
  no_valid_viewpoint,  // frontiers exist but none has a valid viewpoint
  all_blacklisted,     // every valid viewpoint is blacklisted
  no_path,             // the rest: none reachable on the costmap
  capacity_reached,    // the rest: some could not be costed for lack of capacity
  invalid_robot,       // robot outside the costmap / planner not reserved
};
const char* to_string(SelectionOutcome outcome);

struct CandidateCost {
  std::size_t viewpoint_index = 0;
  CandidateOutcome outcome = CandidateOutcome::no_viewpoint;
  double path_length_m = 0.0;  // L
  double turn_rad = 0.0;       // A
  int switch_indicator = 1;    // I
  double cost_m = 0.0;         // C
  double first_heading_rad = 0.0;
  double last_heading_rad = 0.0;
};

struct Selection {
  SelectionOutcome outcome = SelectionOutcome::no_frontier;
  std::size_t viewpoint_index = 0;  // valid when outcome == selected
  double cost_m = 0.0;
};

class FrontierSelector {
 public:
  static std::size_t bytes_required(const FrontierCostOptions& options, std::size_t max_viewpoints);
  Status reserve(const FrontierCostOptions& options, std::size_t max_viewpoints);

  // Costs every viewpoint and picks the cheapest selectable one. `planner` must be reserved for
  // the costmap's cell count; its distance field is left in place for path extraction to the
  // chosen viewpoint. Runs the whole bounded search (max_expansions) in one call.
  Selection select(const Costmap& costmap, GridPlanner& planner, const Pose2& robot,
                   const FixedVector<Viewpoint>& viewpoints, const FrontierDetector& detector,
                   const PreviousGoal& previous_goal, const Blacklist& blacklist);

  // The same, sliced over ticks: begin(), then step(expansions this tick) until it returns true,
  // then result(). Every input must stay unchanged until then (they are held by reference).
  // The total work is still bounded by max_expansions.
  void begin(const Costmap& costmap, GridPlanner& planner, const Pose2& robot,
             const FixedVector<Viewpoint>& viewpoints, const FrontierDetector& detector,
             const PreviousGoal& previous_goal, const Blacklist& blacklist);
  bool step(std::size_t max_expansions);
  bool done() const { return done_; }
  const Selection& result() const { return result_; }

  const FixedVector<CandidateCost>& costs() const { return costs_; }
  const FrontierCostOptions& options() const { return options_; }

  // A(R, V) from the two path headings (radians).
  static double turn_rad(double robot_yaw_rad, double first_heading_rad, double last_heading_rad,
                         double viewpoint_yaw_rad);
  // C = L + beta A + zeta I.
  double cost_m(double path_length_m, double turn_rad, int switch_indicator) const;
  bool matches_previous(const PreviousGoal& previous, const Viewpoint& viewpoint,
                        const Frontier& frontier) const;

 private:
  bool wanted(const Viewpoint& v) const;
  bool all_wanted_settled() const;
  void finish();

  FrontierCostOptions options_;
  FixedVector<CandidateCost> costs_;
  FixedVector<CellIndex> path_;
  const Costmap* costmap_ = nullptr;
  GridPlanner* planner_ = nullptr;
  Pose2 robot_;
  const FixedVector<Viewpoint>* viewpoints_ = nullptr;
  const FrontierDetector* detector_ = nullptr;
  PreviousGoal previous_;
  const Blacklist* blacklist_ = nullptr;
  std::size_t remaining_ = 0;
  bool done_ = true;
  Selection result_;
};

}  // namespace sae::algos
