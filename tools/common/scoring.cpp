#include "tools/common/scoring.hpp"

#include <cmath>
#include <deque>

#include "hal/support/random.hpp"
#include "platform/sim/stereo_renderer.hpp"
#include "tools/common/alignment.hpp"

namespace sae::tools {

ExplorableArea explorable_area(const sim::World& world, const CoverageOptions& options) {
  ExplorableArea out;
  const std::size_t n =
      static_cast<std::size_t>(world.width) * static_cast<std::size_t>(world.height);
  out.explorable.assign(n, 0);
  if (n == 0 || world.clearance_m.size() != n) return out;
  // 1. Cells the robot centre can reach: clearance >= radius, 8-connected to the start.
  std::vector<std::uint8_t> reach(n, 0);
  std::deque<std::size_t> queue;
  int sc, sr;
  world.cell_of(world.start.position(), sc, sr);
  if (!world.in_bounds(sc, sr)) return out;
  const auto fits = [&](int c, int r) {
    return world.in_bounds(c, r) && world.clearance_m[world.index(c, r)] >= options.robot_radius_m;
  };
  if (!fits(sc, sr)) return out;
  reach[world.index(sc, sr)] = 1;
  queue.push_back(world.index(sc, sr));
  while (!queue.empty()) {
    const std::size_t i = queue.front();
    queue.pop_front();
    const int c = static_cast<int>(i % static_cast<std::size_t>(world.width));
    const int r = static_cast<int>(i / static_cast<std::size_t>(world.width));
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        if (!dc && !dr) continue;
        if (!fits(c + dc, r + dr)) continue;
        const std::size_t j = world.index(c + dc, r + dr);
        if (reach[j]) continue;
        reach[j] = 1;
        queue.push_back(j);
      }
  }
  // 2. Free cells within the visibility margin of the reachable set, through free space
  //    (breadth-first, 4-connected, depth in cells).
  const int max_depth =
      static_cast<int>(std::ceil(options.visibility_margin_m / world.resolution_m));
  std::vector<int> depth(n, -1);
  for (std::size_t i = 0; i < n; ++i)
    if (reach[i]) {
      depth[i] = 0;
      queue.push_back(i);
    }
  while (!queue.empty()) {
    const std::size_t i = queue.front();
    queue.pop_front();
    out.explorable[i] = 1;
    if (depth[i] >= max_depth) continue;
    const int c = static_cast<int>(i % static_cast<std::size_t>(world.width));
    const int r = static_cast<int>(i / static_cast<std::size_t>(world.width));
    const int dcs[4] = {1, -1, 0, 0}, drs[4] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int nc = c + dcs[k], nr = r + drs[k];
      if (world.occupied_cell(nc, nr)) continue;
      const std::size_t j = world.index(nc, nr);
      if (depth[j] >= 0) continue;
      depth[j] = depth[i] + 1;
      queue.push_back(j);
    }
  }
  for (std::size_t i = 0; i < n; ++i) out.cells += out.explorable[i];
  out.area_m2 = static_cast<double>(out.cells) * world.resolution_m * world.resolution_m;
  return out;
}

double coverage(const sim::World& world, const ExplorableArea& area,
                const algos::OccupancyGrid& map) {
  if (area.cells == 0) return 0.0;
  const Pose2 world_to_map = world.start.inverse();
  std::size_t covered = 0;
  for (int r = 0; r < world.height; ++r)
    for (int c = 0; c < world.width; ++c) {
      if (!area.explorable[world.index(c, r)]) continue;
      const Point2 p = world_to_map.transform(world.center_of(c, r));
      const algos::CellIndex cell = map.cell_at(p);
      const algos::CellState state = map.state_or_unknown(cell);
      if (state == algos::CellState::free) {
        ++covered;
      } else if (state == algos::CellState::occupied) {
        // The map grid is not aligned with the truth raster (it is anchored at the start pose,
        // half a cell off and possibly rotated), so the map cell holding a free truth cell next
        // to a wall straddles the wall: occupied is the correct state of that map cell. It counts
        // as explored when it truly overlaps an obstacle, i.e. its centre lies within half a cell
        // diagonal of a true obstacle cell (measured as a square).
        const Point2 centre_world = world.start.transform(map.center_of(cell));
        const double half_diagonal_m = 0.5 * std::sqrt(2.0) * map.resolution_m() + 1e-9;
        if (world.distance_to_obstacle_m(centre_world, 2.0 * half_diagonal_m) <= half_diagonal_m)
          ++covered;
      }
    }
  return static_cast<double>(covered) / static_cast<double>(area.cells);
}

double map_accuracy(const sim::World& world, const algos::OccupancyGrid& map, int tolerance_cells) {
  std::size_t occupied = 0, near_truth = 0;
  const double tolerance_m = tolerance_cells * map.resolution_m();
  for (std::size_t i = 0; i < map.cell_count(); ++i) {
    if (map.state_at(i) != algos::CellState::occupied) continue;
    ++occupied;
    const Point2 p = world.start.transform(map.center_of(map.cell_of_index(i)));
    // Distance from the map cell centre to the nearest true obstacle cell (as a square).
    if (world.distance_to_obstacle_m(p, tolerance_m + world.resolution_m) <= tolerance_m)
      ++near_truth;
  }
  return occupied == 0 ? 1.0 : static_cast<double>(near_truth) / static_cast<double>(occupied);
}

double map_accuracy_aligned(const sim::World& world, const algos::OccupancyGrid& map,
                            int tolerance_cells, const Similarity2& map_to_true_map) {
  std::size_t occupied = 0, near_truth = 0;
  const double tolerance_m = tolerance_cells * map.resolution_m();
  for (std::size_t i = 0; i < map.cell_count(); ++i) {
    if (map.state_at(i) != algos::CellState::occupied) continue;
    ++occupied;
    const Point2 p =
        world.start.transform(map_to_true_map.apply(map.center_of(map.cell_of_index(i))));
    if (world.distance_to_obstacle_m(p, tolerance_m + world.resolution_m) <= tolerance_m)
      ++near_truth;
  }
  return occupied == 0 ? 1.0 : static_cast<double>(near_truth) / static_cast<double>(occupied);
}

std::vector<Pose2> fixed_test_poses(const sim::World& world, const ExplorableArea& area,
                                    std::size_t count, double clearance_m) {
  std::vector<std::size_t> candidates;
  for (int row = 0; row < world.height; ++row)
    for (int column = 0; column < world.width; ++column) {
      const std::size_t i = world.index(column, row);
      if (i >= area.explorable.size() || area.explorable[i] == 0) continue;
      if (world.distance_to_obstacle_m(world.center_of(column, row),
                                       clearance_m + world.resolution_m) < clearance_m)
        continue;
      candidates.push_back(i);
    }
  Random random(sim::world_appearance_seed(world) ^ 0x72656c6f63ull);  // "reloc"
  std::vector<Pose2> out;
  while (out.size() < count && !candidates.empty()) {
    const std::size_t pick = static_cast<std::size_t>(random.below(candidates.size()));
    const std::size_t cell = candidates[pick];
    candidates[pick] = candidates.back();
    candidates.pop_back();
    const int column = static_cast<int>(cell % static_cast<std::size_t>(world.width));
    const int row = static_cast<int>(cell / static_cast<std::size_t>(world.width));
    const Point2 p = world.center_of(column, row);
    out.push_back({p.x, p.y, random.uniform(-kPi, kPi)});
  }
  return out;
}

std::vector<Point2> false_occupied_cells(const sim::World& world, const algos::OccupancyGrid& map,
                                         int tolerance_cells) {
  std::vector<Point2> out;
  const double tolerance_m = tolerance_cells * map.resolution_m();
  for (std::size_t i = 0; i < map.cell_count(); ++i) {
    if (map.state_at(i) != algos::CellState::occupied) continue;
    const Point2 c = map.center_of(map.cell_of_index(i));
    if (world.distance_to_obstacle_m(world.start.transform(c), tolerance_m + world.resolution_m) >
        tolerance_m)
      out.push_back(c);
  }
  return out;
}

double ate_rmse_m(const std::vector<Pose2>& believed_map, const std::vector<Pose2>& true_world,
                  const Pose2& true_start_world) {
  const Pose2 to_map = true_start_world.inverse();
  return rms_distance_m(believed_map, true_world,
                        [&to_map](const Pose2& t) { return to_map.compose(t); });
}

bool pose_is_wrong(const Pose2& estimate, const Pose2& truth) {
  const Pose2 error = truth.between(estimate);
  return std::hypot(error.x, error.y) > kWrongPoseM ||
         std::fabs(wrap_angle(error.yaw)) > kWrongPoseRad;
}

}  // namespace sae::tools
