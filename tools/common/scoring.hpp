#pragma once
// Scores a run against simulator ground truth. Lives in tools (never in the engine): it is the only
// place where the believed map and the true world meet.
#include <cstddef>
#include <vector>

#include "algos/mapping/occupancy_grid.hpp"
#include "hal/support/pose2.hpp"
#include "platform/sim/world.hpp"
#include "tools/common/alignment.hpp"

namespace sae::tools {

struct CoverageOptions {
  double robot_radius_m = 0.17;
  // Free cells count as explorable when they lie within this free-space distance of a cell the
  // robot centre can reach: what a narrow-FoV sensor sees from reachable poses, without counting
  // space behind gaps the robot cannot pass.
  double visibility_margin_m = 1.0;
};

// The explorable free cells of a world: the target of the coverage figure. Computed once per world.
struct ExplorableArea {
  std::vector<std::uint8_t> explorable;  // per world cell, 1 = counts for coverage
  std::size_t cells = 0;
  double area_m2 = 0.0;
};
ExplorableArea explorable_area(const sim::World& world, const CoverageOptions& options);

// Fraction of the explorable true free area that the map has explored correctly, compared in the
// true frame: each explorable world cell is looked up in the map through the true start pose and
// counts when the map cell there is free, or occupied while that map cell overlaps a true obstacle
// (a free truth cell beside a wall falls into a map cell that straddles the wall, because the map
// grid is anchored at the start pose, not at the truth raster). Unknown never counts.
double coverage(const sim::World& world, const ExplorableArea& area,
                const algos::OccupancyGrid& map);

// Fraction of occupied map cells within `tolerance_cells` map cells of a true obstacle.
double map_accuracy(const sim::World& world, const algos::OccupancyGrid& map, int tolerance_cells);
// The same with every occupied cell centre first moved by `map_to_true_map` (map frame -> the
// true map frame, e.g. the similarity fitted from the final keyframe poses to the true ones), so
// a map that is right up to scale, rotation and offset scores as right. The tolerance stays in
// metres of the true frame.
double map_accuracy_aligned(const sim::World& world, const algos::OccupancyGrid& map,
                            int tolerance_cells, const Similarity2& map_to_true_map);
// `count` test poses (world frame) for post-exploration relocalisation, fixed by the world alone
// (seeded from its raster, like its appearance) so every map of that world is tested at the same
// places: explorable cells with at least `clearance_m` to the nearest obstacle, drawn without
// repetition, each with a drawn heading. Fewer when the world has fewer such cells.
std::vector<Pose2> fixed_test_poses(const sim::World& world, const ExplorableArea& area,
                                    std::size_t count, double clearance_m);
// The occupied map cells (centres, map frame) that map_accuracy counts as wrong.
std::vector<Point2> false_occupied_cells(const sim::World& world, const algos::OccupancyGrid& map,
                                         int tolerance_cells);

// Root-mean-square position error between the believed trajectory (map frame) and the true one
// expressed in the map frame (the map frame is the true start pose, so no alignment is fitted).
double ate_rmse_m(const std::vector<Pose2>& believed_map, const std::vector<Pose2>& true_world,
                  const Pose2& true_start_world);

// A pose estimate (a loop-closure measurement, a relocalisation) is wrong when it is off from the
// truth by more than 0.3 m or 10 degrees (the criterion for false closures).
constexpr double kWrongPoseM = 0.3;
constexpr double kWrongPoseRad = 10.0 * kPi / 180.0;
bool pose_is_wrong(const Pose2& estimate, const Pose2& truth);

}  // namespace sae::tools
