// Fuzzes the planners' passes sliced over ticks (issue 13) on arbitrary grids: the explorer's
// sliced plan (costmap update, A*, the relaxed retry and its rebuilds), dropped after an
// arbitrary number of slices and made again, the travel planner's snap to the nearest reachable
// cell, and the GGS route in slices. Byte layout: width, height, robot x, robot y, target x,
// target y, slice sizes, drop point, relaxed margin on/off, then 2 bits per cell (0 unknown,
// 1 free, 2 occupied, 3 free). Invariants, abort() on a violation:
//  - a sliced plan ends with the status and path length of the same plan made in one go by a
//    fresh explorer, and no slice does more work than its settings allow;
//  - a plan dropped in any stage leaves a costmap that the next plan makes equal, cell for cell,
//    to a costmap built from scratch;
//  - a travel plan ends (found or failed) within a bounded number of slices, and a found path
//    ends on a non-lethal cell;
//  - the GGS route planned in slices equals the one planned in one go.
#include <cstdint>
#include <cstdlib>

#include "algos/mapping/occupancy_grid.hpp"
#include "algos/planning/costmap.hpp"
#include "fsm/planners/frontier_explorer.hpp"
#include "fsm/planners/ggs_planner.hpp"
#include "fsm/planners/travel_planner.hpp"
#include "fuzz/fuzz_grid.hpp"

using namespace sae;

namespace {
void require(bool condition) {
  if (!condition) std::abort();
}

bool costs_equal(const algos::Costmap& a, const algos::Costmap& b) {
  if (a.cell_count() != b.cell_count()) return false;
  for (std::size_t i = 0; i < a.cell_count(); ++i)
    if (a.cost_at(i) != b.cost_at(i)) return false;
  return true;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 10) return 0;
  const int w = 8 + data[0] % 57, h = 8 + data[1] % 57;
  const algos::OccupancyGrid grid = fuzz::grid_from_bits(w, h, data + 10, size - 10, 1u);
  const Point2 robot = grid.center_of({data[2] % w, data[3] % h});
  const Point2 target = grid.center_of({data[4] % w, data[5] % h});
  const std::size_t max_expansions = 1 + data[6] % 200;
  fsm::FrontierExplorerOptions options;
  options.search.max_nodes = 8192;  // every cell of the largest grid (64 x 64) fits: fast inputs
  options.costmap_cells_per_step = 1000 + 100 * (data[7] % 32);
  options.relaxed_margin_m = (data[9] & 1u) != 0 ? 0.0 : -1.0;
  const int drop_after = data[8] % 64;

  // The plan made in one go by a fresh explorer: the reference.
  fsm::FrontierExplorer whole;
  require(static_cast<bool>(whole.reserve(options, grid)));
  std::uint64_t whole_work = 0;
  const algos::SearchStatus expected =
      whole.plan_to(grid, Pose2{robot.x, robot.y, 0.0}, target, whole_work);

  // The same plan in slices, first dropped after `drop_after` slices and made again.
  fsm::FrontierExplorer sliced;
  require(static_cast<bool>(sliced.reserve(options, grid)));
  const int side = 2 * 20 + 1;  // the escape window at 1 m and 0.05 m cells
  const std::uint64_t slice_bound =
      std::max<std::uint64_t>(
          options.costmap_cells_per_step + static_cast<std::uint64_t>(w > h ? w : h),
          max_expansions) +
      static_cast<std::uint64_t>(side * side);
  for (int attempt = 0; attempt < 2; ++attempt) {
    std::uint64_t work = 0;
    algos::SearchStatus status = algos::SearchStatus::idle;
    bool done =
        sliced.begin_plan(grid, Pose2{robot.x, robot.y, 0.0}, target, max_expansions, work, status);
    require(work <= slice_bound);
    int slices = 1;
    while (!done) {
      if (attempt == 0 && slices == drop_after) break;
      const std::uint64_t before = work;
      done = sliced.continue_plan(max_expansions, work, status);
      require(work - before <= slice_bound);
      require(++slices < 10000000);
    }
    if (attempt == 0 && !done) {
      sliced.abandon_plan();
      require(!sliced.planning());
      continue;
    }
    require(status == expected);
    if (status == algos::SearchStatus::found) {
      require(sliced.path_length_m() == whole.path_length_m());
      require(sliced.path().size() == whole.path().size());
    }
    if (attempt == 0) break;  // it ended before the drop point
  }
  algos::Costmap reference;
  require(static_cast<bool>(reference.reserve(options.costmap, grid)));
  require(reference.build(grid) == algos::Costmap::BuildResult::built);
  require(costs_equal(sliced.costmap(), reference));

  // The travel planner, with the snap to the nearest reachable cell.
  fsm::ReachableCells reach;
  require(static_cast<bool>(reach.reserve(grid.cell_count())));
  fsm::TravelPlanner travel;
  fsm::TravelSlice slice;
  slice.max_expansions = max_expansions;
  slice.max_cells = 1 + data[7];
  travel.begin(target, 0.05 * (data[9] >> 1));
  std::uint64_t work = 0;
  fsm::TravelPlanner::Progress progress = fsm::TravelPlanner::Progress::running;
  for (int slices = 0; progress == fsm::TravelPlanner::Progress::running; ++slices) {
    require(slices < 10000000);
    progress = travel.step(sliced, reach, grid, Pose2{robot.x, robot.y, 0.0}, slice, work);
  }
  if (progress == fsm::TravelPlanner::Progress::found) {
    require(sliced.path().size() >= 1);
    const Point2 end = sliced.path()[sliced.path().size() - 1];
    require(!sliced.costmap().lethal(sliced.costmap().cell_at(end)));
  }

  // GGS on the keyframes given by the remaining bytes (pairs of cell coordinates).
  FixedVector<fsm::SnapshotKeyframe> keyframes(32);
  for (std::size_t i = 10; i + 1 < size && keyframes.size() < 32; i += 2) {
    fsm::SnapshotKeyframe k;
    k.id = static_cast<std::uint32_t>(keyframes.size());
    const Point2 p = grid.center_of({data[i] % w, data[i + 1] % h});
    k.pose = Pose2{p.x, p.y, 0.0};
    keyframes.push_back(k);
  }
  fsm::GgsOptions ggs_options;
  ggs_options.max_points = 64;
  ggs_options.snap_radius_m = 0.05 * (1 + data[9] % 16);
  fsm::GgsPlanner ggs_whole, ggs_sliced;
  require(static_cast<bool>(ggs_whole.reserve(ggs_options, grid.cell_count())));
  require(static_cast<bool>(ggs_sliced.reserve(ggs_options, grid.cell_count())));
  std::uint64_t ggs_work_whole = 0, ggs_work_sliced = 0;
  const fsm::GgsOutcome route = ggs_whole.plan(reference, keyframes, robot, ggs_work_whole);
  fsm::GgsOutcome outcome = ggs_sliced.begin(reference, keyframes, robot, ggs_work_sliced);
  for (int slices = 0; outcome == fsm::GgsOutcome::running; ++slices) {
    require(slices < 10000000);
    outcome = ggs_sliced.step(1 + data[6], ggs_work_sliced);
  }
  require(outcome == route);
  require(ggs_work_sliced == ggs_work_whole);
  require(ggs_sliced.route().size() == ggs_whole.route().size());
  for (std::size_t i = 0; i < ggs_whole.route().size(); ++i)
    require(ggs_sliced.route()[i].x == ggs_whole.route()[i].x &&
            ggs_sliced.route()[i].y == ggs_whole.route()[i].y);
  return 0;
}
