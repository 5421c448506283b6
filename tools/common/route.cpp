#include "tools/common/route.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

namespace sae::tools {

namespace {

struct Search {
  std::vector<double> cost;
  std::vector<int> parent;
};

// Dijkstra over cells with enough clearance, 8-connected, preferring the middle of free space.
Search dijkstra(const sim::World& world, std::size_t source, double clearance_m) {
  const std::size_t n = world.occupied.size();
  Search s;
  s.cost.assign(n, std::numeric_limits<double>::infinity());
  s.parent.assign(n, -1);
  using Item = std::pair<double, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  s.cost[source] = 0.0;
  open.push({0.0, source});
  while (!open.empty()) {
    const auto [c, i] = open.top();
    open.pop();
    if (c > s.cost[i]) continue;
    const int col = static_cast<int>(i % static_cast<std::size_t>(world.width));
    const int row = static_cast<int>(i / static_cast<std::size_t>(world.width));
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        if (!dc && !dr) continue;
        const int nc = col + dc, nr = row + dr;
        if (!world.in_bounds(nc, nr)) continue;
        const std::size_t j = world.index(nc, nr);
        const double clearance = world.clearance_m[j];
        if (clearance < clearance_m) continue;
        const double step = (dc && dr ? std::sqrt(2.0) : 1.0) * world.resolution_m;
        const double nc_cost = c + step * (1.0 + 0.5 / std::max(clearance, 0.05));
        if (nc_cost < s.cost[j]) {
          s.cost[j] = nc_cost;
          s.parent[j] = static_cast<int>(i);
          open.push({nc_cost, j});
        }
      }
  }
  return s;
}

}  // namespace

std::vector<Point2> scripted_tour(const sim::World& world, const TourOptions& options) {
  std::vector<Point2> out;
  if (world.clearance_m.size() != world.occupied.size()) return out;
  int sc, sr;
  world.cell_of(world.start.position(), sc, sr);
  if (!world.in_bounds(sc, sr)) return out;
  const std::size_t start = world.index(sc, sr);
  const Search from_start = dijkstra(world, start, options.clearance_m);

  // Targets: room centres when the world has rooms, else far-apart reachable cells.
  std::vector<std::size_t> targets;
  const auto nearest_reachable = [&](Point2 p) -> long {
    long best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < world.occupied.size(); ++i) {
      if (!std::isfinite(from_start.cost[i])) continue;
      const Point2 c = world.center_of(static_cast<int>(i % static_cast<std::size_t>(world.width)),
                                       static_cast<int>(i / static_cast<std::size_t>(world.width)));
      const double d = std::hypot(c.x - p.x, c.y - p.y) - 0.2 * world.clearance_m[i];
      if (d < best_d) best_d = d, best = static_cast<long>(i);
    }
    return best;
  };
  for (const auto& room : world.rooms) {
    if (static_cast<int>(targets.size()) >= options.max_targets) break;
    const long t =
        nearest_reachable({0.5 * (room.min.x + room.max.x), 0.5 * (room.min.y + room.max.y)});
    if (t >= 0 && static_cast<std::size_t>(t) != start)
      targets.push_back(static_cast<std::size_t>(t));
  }
  if (targets.empty()) {
    // Farthest-point sampling over reachable cells (by path cost).
    std::vector<double> nearest(world.occupied.size(), std::numeric_limits<double>::infinity());
    std::vector<std::size_t> chosen{start};
    for (int k = 0; k < options.max_targets; ++k) {
      const Search& last =
          k == 0 ? from_start : dijkstra(world, chosen.back(), options.clearance_m);
      std::size_t best = start;
      double best_d = 1.0;  // at least a metre from every chosen cell
      for (std::size_t i = 0; i < nearest.size(); ++i) {
        if (!std::isfinite(from_start.cost[i])) continue;
        nearest[i] = std::min(nearest[i], last.cost[i]);
        if (nearest[i] > best_d && std::isfinite(nearest[i])) best_d = nearest[i], best = i;
      }
      if (best == start) break;
      chosen.push_back(best);
      targets.push_back(best);
    }
  }
  // Visit in greedy nearest-next order, then home.
  std::vector<std::size_t> order;
  std::vector<bool> used(targets.size(), false);
  std::size_t here = start;
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const Search s = dijkstra(world, here, options.clearance_m);
    long best = -1;
    for (std::size_t t = 0; t < targets.size(); ++t)
      if (!used[t] && std::isfinite(s.cost[targets[t]]) &&
          (best < 0 || s.cost[targets[t]] < s.cost[targets[static_cast<std::size_t>(best)]]))
        best = static_cast<long>(t);
    if (best < 0) break;
    used[static_cast<std::size_t>(best)] = true;
    order.push_back(targets[static_cast<std::size_t>(best)]);
    here = targets[static_cast<std::size_t>(best)];
  }
  order.push_back(start);

  const Pose2 to_map = world.start.inverse();
  std::vector<Point2> cells_world{world.start.position()};
  here = start;
  for (const std::size_t goal : order) {
    const Search s = dijkstra(world, here, options.clearance_m);
    if (!std::isfinite(s.cost[goal])) continue;
    std::vector<std::size_t> leg;
    for (long i = static_cast<long>(goal); i >= 0 && static_cast<std::size_t>(i) != here;
         i = s.parent[static_cast<std::size_t>(i)])
      leg.push_back(static_cast<std::size_t>(i));
    std::reverse(leg.begin(), leg.end());
    for (const std::size_t i : leg)
      cells_world.push_back(
          world.center_of(static_cast<int>(i % static_cast<std::size_t>(world.width)),
                          static_cast<int>(i / static_cast<std::size_t>(world.width))));
    here = goal;
  }
  // Resample at the waypoint spacing, in the map frame.
  double since = 0.0;
  out.push_back(to_map.transform(cells_world.front()));
  for (std::size_t i = 1; i < cells_world.size(); ++i) {
    since += distance(cells_world[i], cells_world[i - 1]);
    if (since >= options.spacing_m || i + 1 == cells_world.size()) {
      out.push_back(to_map.transform(cells_world[i]));
      since = 0.0;
    }
  }
  return out;
}

}  // namespace sae::tools
