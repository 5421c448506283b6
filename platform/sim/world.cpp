#include "platform/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sae::sim {

void World::cell_of(const Point2& p, int& column, int& row) const {
  column = static_cast<int>(std::floor((p.x - origin.x) / resolution_m));
  row = static_cast<int>(std::floor((p.y - origin.y) / resolution_m));
}

Point2 World::center_of(int column, int row) const {
  return {origin.x + (column + 0.5) * resolution_m, origin.y + (row + 0.5) * resolution_m};
}

bool World::occupied_at(const Point2& p) const {
  int column = 0, row = 0;
  cell_of(p, column, row);
  return occupied_cell(column, row);
}

double World::clearance_at(const Point2& p) const {
  int column = 0, row = 0;
  cell_of(p, column, row);
  if (!in_bounds(column, row) || clearance_m.empty()) return 0.0;
  return clearance_m[index(column, row)];
}

double World::distance_to_obstacle_m(const Point2& p, double search_radius_m) const {
  Point2 nearest;
  return nearest_obstacle_m(p, search_radius_m, nearest);
}

double World::nearest_obstacle_m(const Point2& p, double search_radius_m, Point2& nearest) const {
  int c0 = 0, r0 = 0, c1 = 0, r1 = 0;
  cell_of({p.x - search_radius_m, p.y - search_radius_m}, c0, r0);
  cell_of({p.x + search_radius_m, p.y + search_radius_m}, c1, r1);
  double best_sq = search_radius_m * search_radius_m;
  nearest = p;
  for (int row = r0; row <= r1; ++row) {
    const double y_lo = origin.y + row * resolution_m;
    const double qy = std::min(std::max(p.y, y_lo), y_lo + resolution_m);
    const double dy = qy - p.y;
    if (dy * dy >= best_sq) continue;
    for (int column = c0; column <= c1; ++column) {
      if (!occupied_cell(column, row)) continue;
      const double x_lo = origin.x + column * resolution_m;
      const double qx = std::min(std::max(p.x, x_lo), x_lo + resolution_m);
      const double dx = qx - p.x;
      const double d_sq = dx * dx + dy * dy;
      if (d_sq < best_sq) {
        best_sq = d_sq;
        nearest = {qx, qy};
      }
    }
  }
  return std::sqrt(best_sq);
}

std::size_t World::free_cells() const {
  std::size_t n = 0;
  for (const auto v : occupied) n += v == 0 ? 1 : 0;
  return n;
}

double World::free_area_m2() const {
  return static_cast<double>(free_cells()) * resolution_m * resolution_m;
}

namespace {
// 1-D squared distance transform of sampled function f (Felzenszwalb & Huttenlocher 2012).
void distance_transform_1d(const double* f, int n, double* d, int* v, double* z) {
  int k = 0;
  v[0] = 0;
  z[0] = -std::numeric_limits<double>::infinity();
  z[1] = std::numeric_limits<double>::infinity();
  for (int q = 1; q < n; ++q) {
    const double fq = f[q] + static_cast<double>(q) * q;
    double s = (fq - (f[v[k]] + static_cast<double>(v[k]) * v[k])) / (2.0 * (q - v[k]));
    while (s <= z[k]) {
      --k;
      s = (fq - (f[v[k]] + static_cast<double>(v[k]) * v[k])) / (2.0 * (q - v[k]));
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = std::numeric_limits<double>::infinity();
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    const double dq = static_cast<double>(q - v[k]);
    d[q] = dq * dq + f[v[k]];
  }
}
}  // namespace

void World::compute_clearance() {
  // The raster is padded by one obstacle ring so that the outside counts as obstacle.
  const int w = width + 2, h = height + 2;
  // Larger than any squared in-raster distance, small enough to keep full precision.
  const double big = 4.0 * (static_cast<double>(w) * w + static_cast<double>(h) * h) + 1.0;
  std::vector<double> grid(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), big);
  for (int row = 0; row < h; ++row) {
    for (int column = 0; column < w; ++column) {
      if (occupied_cell(column - 1, row - 1))
        grid[static_cast<std::size_t>(row) * w + column] = 0.0;
    }
  }
  const int n = std::max(w, h);
  std::vector<double> f(n), d(n), z(n + 1);
  std::vector<int> v(n);
  for (int column = 0; column < w; ++column) {
    for (int row = 0; row < h; ++row) f[row] = grid[static_cast<std::size_t>(row) * w + column];
    distance_transform_1d(f.data(), h, d.data(), v.data(), z.data());
    for (int row = 0; row < h; ++row) grid[static_cast<std::size_t>(row) * w + column] = d[row];
  }
  for (int row = 0; row < h; ++row) {
    double* line = &grid[static_cast<std::size_t>(row) * w];
    std::copy(line, line + w, f.begin());
    distance_transform_1d(f.data(), w, d.data(), v.data(), z.data());
    std::copy(d.begin(), d.begin() + w, line);
  }
  clearance_m.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0.0f);
  for (int row = 0; row < height; ++row) {
    for (int column = 0; column < width; ++column) {
      clearance_m[index(column, row)] = static_cast<float>(
          std::sqrt(grid[static_cast<std::size_t>(row + 1) * w + column + 1]) * resolution_m);
    }
  }
}

Status World::validate() const {
  if (!(resolution_m > 0.0) || !std::isfinite(resolution_m) || resolution_m > 10.0)
    return Status::error("world '" + name + "': resolution_m " + std::to_string(resolution_m) +
                         " must be in (0, 10] m");
  if (width <= 0 || height <= 0)
    return Status::error("world '" + name + "': empty raster (" + std::to_string(width) + " x " +
                         std::to_string(height) + " cells)");
  if (static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height) > kMaxWorldCells)
    return Status::error("world '" + name + "': " + std::to_string(width) + " x " +
                         std::to_string(height) + " cells, more than the " +
                         std::to_string(kMaxWorldCells) + " cells a world may have");
  if (occupied.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height))
    return Status::error("world '" + name + "': occupied has " + std::to_string(occupied.size()) +
                         " cells, expected width*height");
  if (!std::isfinite(start.x) || !std::isfinite(start.y) || !std::isfinite(start.yaw))
    return Status::error("world '" + name + "': start pose is not finite");
  if (occupied_at(start.position()))
    return Status::error("world '" + name + "': start (" + std::to_string(start.x) + ", " +
                         std::to_string(start.y) + ") m is inside an obstacle");
  return Status::ok();
}

World make_rectangle_room(double interior_width_m, double interior_height_m, double resolution_m,
                          double wall_m) {
  World world;
  world.name = "rectangle-room";
  world.resolution_m = resolution_m;
  world.origin = {-wall_m, -wall_m};
  world.width = static_cast<int>(std::lround((interior_width_m + 2 * wall_m) / resolution_m));
  world.height = static_cast<int>(std::lround((interior_height_m + 2 * wall_m) / resolution_m));
  world.occupied.assign(static_cast<std::size_t>(world.width) * world.height, 1);
  fill_box(world, {0.0, 0.0}, {interior_width_m, interior_height_m}, 0);
  world.start = {0.5 * interior_width_m, 0.5 * interior_height_m, 0.0};
  world.rooms.push_back({"room", {0.0, 0.0}, {interior_width_m, interior_height_m}});
  world.compute_clearance();
  return world;
}

void fill_box(World& world, const Point2& min, const Point2& max, std::uint8_t value) {
  const double res = world.resolution_m;
  // Cells whose centre lies in [min, max): first index with centre >= min, last with centre < max.
  const int c0 = static_cast<int>(std::ceil((min.x - world.origin.x) / res - 0.5 - 1e-9));
  const int c1 = static_cast<int>(std::ceil((max.x - world.origin.x) / res - 0.5 - 1e-9)) - 1;
  const int r0 = static_cast<int>(std::ceil((min.y - world.origin.y) / res - 0.5 - 1e-9));
  const int r1 = static_cast<int>(std::ceil((max.y - world.origin.y) / res - 0.5 - 1e-9)) - 1;
  for (int row = std::max(0, r0); row <= std::min(world.height - 1, r1); ++row)
    for (int column = std::max(0, c0); column <= std::min(world.width - 1, c1); ++column)
      world.occupied[world.index(column, row)] = value;
}

Status load_world(const std::string& path, World& out) {
  const auto ends_with = [&](const char* suffix) {
    const std::string s(suffix);
    return path.size() >= s.size() && path.compare(path.size() - s.size(), s.size(), s) == 0;
  };
  const std::string generated = "generated:";
  if (path.compare(0, generated.size(), generated) == 0) {
    const std::string digits = path.substr(generated.size());
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos)
      return Status::error("load_world: '" + path + "': expected generated:<decimal seed>");
    return generate_home(std::stoull(digits), HomeGeneratorOptions{}, out);
  }
  if (ends_with(".yaml") || ends_with(".yml")) return load_ros_map(path, out);
  if (ends_with(".json")) return load_houseexpo(path, 0.05, out);
  return Status::error("load_world: '" + path +
                       "': unknown world type (expected .yaml, .yml, .json or generated:<seed>)");
}

}  // namespace sae::sim
