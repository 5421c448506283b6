// Procedural home: a rectangular house with a hallway across it, living room and kitchen on one
// side, bathroom and bedrooms on the other, doors onto the hallway, furniture against walls and a
// few free-standing tables. Deterministic in the seed (all draws from sae::Random streams derived
// from it); the free area is steered to a target by rescaling the house width.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "hal/support/random.hpp"
#include "platform/sim/world.hpp"

namespace sae::sim {

Status HomeGeneratorOptions::validate() const {
  ValidationReport report("HomeGeneratorOptions");
  report.require_range("min_area_m2", min_area_m2, 40.0, 1000.0, "m^2");
  report.require_range("max_area_m2", max_area_m2, 40.0, 1000.0, "m^2");
  report.require(max_area_m2 >= min_area_m2 * 1.1, "max_area_m2 (" + std::to_string(max_area_m2) +
                                                       ") must be >= 1.1 * min_area_m2 (" +
                                                       std::to_string(min_area_m2) + ") m^2");
  report.require_range("resolution_m", resolution_m, 0.01, 0.2, "m");
  report.require(wall_thickness_m >= resolution_m && wall_thickness_m <= 0.5,
                 "wall_thickness_m " + std::to_string(wall_thickness_m) +
                     " m must be in [resolution_m, 0.5] m");
  report.require(door_min_width_m >= 2.0 * robot_radius_m + 2.0 * resolution_m,
                 "door_min_width_m " + std::to_string(door_min_width_m) +
                     " m must leave the robot (radius_m " + std::to_string(robot_radius_m) +
                     ") a cell of play on each side");
  report.require(door_max_width_m >= door_min_width_m && door_max_width_m <= 2.0,
                 "door_max_width_m " + std::to_string(door_max_width_m) +
                     " m must be in [door_min_width_m, 2] m");
  report.require_range("hallway_width_m", hallway_width_m, 0.8, 3.0, "m");
  report.require(
      min_passage_m >= 2.0 * robot_radius_m && min_passage_m <= 2.0,
      "min_passage_m " + std::to_string(min_passage_m) + " m must be in [2 * robot_radius_m, 2] m");
  report.require_range("robot_radius_m", robot_radius_m, 0.05, 0.5, "m");
  report.require_range("start_clearance_m", start_clearance_m, robot_radius_m, 1.5, "m");
  report.require_range("outside_margin_m", outside_margin_m, 0.0, 5.0, "m");
  report.require(
      max_furniture_per_room >= 0 && max_furniture_per_room <= 16,
      "max_furniture_per_room " + std::to_string(max_furniture_per_room) + " outside [0, 16]");
  return report.status();
}

namespace {

struct Rect {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  double width() const { return x1 - x0; }
  double height() const { return y1 - y0; }
};

double gap_between(const Rect& a, const Rect& b) {
  const double gx = std::max({0.0, a.x0 - b.x1, b.x0 - a.x1});
  const double gy = std::max({0.0, a.y0 - b.y1, b.y0 - a.y1});
  return std::max(gx, gy);
}
bool overlaps(const Rect& a, const Rect& b) {
  return a.x0 < b.x1 && b.x0 < a.x1 && a.y0 < b.y1 && b.y0 < a.y1;
}

struct Room {
  std::string kind;
  Rect area;
  std::vector<Rect> keep_out;  // in front of doors
  std::vector<Rect> furniture;
};

struct Layout {
  std::vector<Room> rooms;
  std::vector<Rect> doors;
  double width_m = 0, depth_m = 0;
};

struct PieceSize {
  double along_min, along_max, depth_min, depth_max;
  bool against_wall;
};

std::vector<PieceSize> catalogue(const std::string& kind) {
  if (kind == "living_room")
    return {{1.8, 2.2, 0.85, 0.95, true},   // sofa
            {1.2, 1.6, 0.40, 0.50, true},   // tv stand
            {0.9, 1.2, 0.50, 0.70, false},  // coffee table
            {0.8, 1.4, 0.30, 0.40, true}};  // shelf
  if (kind == "kitchen")
    return {{1.8, 3.0, 0.60, 0.60, true},   // counter
            {1.0, 1.4, 0.70, 0.90, false},  // table
            {0.7, 0.7, 0.70, 0.70, true}};  // fridge
  if (kind == "bedroom")
    return {{0.9, 1.6, 1.95, 2.05, true},   // bed, head against the wall
            {1.0, 1.8, 0.60, 0.60, true},   // wardrobe
            {1.0, 1.2, 0.55, 0.65, true}};  // desk
  if (kind == "bathroom")
    return {{1.5, 1.7, 0.70, 0.80, true},   // bathtub
            {0.6, 0.9, 0.40, 0.50, true}};  // cabinet
  return {};
}

double snap(double value, double resolution) { return std::round(value / resolution) * resolution; }

// Places furniture in one room; returns pieces that respect walls, doors and passages.
void furnish(Room& room, const HomeGeneratorOptions& options, Random& random) {
  const auto pieces = catalogue(room.kind);
  const double passage = options.min_passage_m;
  const double res = options.resolution_m;
  const Rect& a = room.area;
  int placed = 0;
  for (const auto& piece : pieces) {
    if (placed >= options.max_furniture_per_room) break;
    const double along = snap(random.uniform(piece.along_min, piece.along_max), res);
    const double depth = snap(random.uniform(piece.depth_min, piece.depth_max), res);
    for (int attempt = 0; attempt < 24; ++attempt) {
      Rect r;
      if (piece.against_wall) {
        const int wall = static_cast<int>(random.below(4));
        const bool horizontal = wall < 2;  // along the bottom or top wall
        const double span = horizontal ? a.width() : a.height();
        const double across = horizontal ? a.height() : a.width();
        if (span < along || across - depth < passage) continue;
        double offset = snap(random.uniform(0.0, span - along), res);
        if (offset < passage) offset = 0.0;
        if (span - along - offset < passage) offset = span - along;
        if (horizontal) {
          r.x0 = a.x0 + offset;
          r.x1 = r.x0 + along;
          r.y0 = wall == 0 ? a.y0 : a.y1 - depth;
          r.y1 = r.y0 + depth;
        } else {
          r.y0 = a.y0 + offset;
          r.y1 = r.y0 + along;
          r.x0 = wall == 2 ? a.x0 : a.x1 - depth;
          r.x1 = r.x0 + depth;
        }
      } else {
        const double margin = passage + 0.2;
        if (a.width() < along + 2 * margin || a.height() < depth + 2 * margin) continue;
        r.x0 = snap(random.uniform(a.x0 + margin, a.x1 - margin - along), res);
        r.y0 = snap(random.uniform(a.y0 + margin, a.y1 - margin - depth), res);
        r.x1 = r.x0 + along;
        r.y1 = r.y0 + depth;
      }
      bool ok =
          r.x0 >= a.x0 - 1e-9 && r.x1 <= a.x1 + 1e-9 && r.y0 >= a.y0 - 1e-9 && r.y1 <= a.y1 + 1e-9;
      // Each side either touches the wall or leaves a passage.
      const double sides[4] = {r.x0 - a.x0, a.x1 - r.x1, r.y0 - a.y0, a.y1 - r.y1};
      for (const double s : sides) ok = ok && (s < 1e-6 || s >= passage - 1e-6);
      for (const auto& k : room.keep_out) ok = ok && !overlaps(r, k);
      for (const auto& f : room.furniture) ok = ok && gap_between(r, f) >= passage - 1e-6;
      if (!ok) continue;
      room.furniture.push_back(r);
      ++placed;
      break;
    }
  }
}

Layout make_layout(double width_m, double bottom_depth_m, double top_depth_m,
                   double living_fraction, int bedrooms, const std::vector<double>& top_weights,
                   double bathroom_width_m, const HomeGeneratorOptions& options,
                   Random& door_random) {
  const double t = options.wall_thickness_m;
  const double res = options.resolution_m;
  Layout layout;
  layout.width_m = width_m;
  const double hall_y0 = bottom_depth_m + t;
  const double hall_y1 = snap(hall_y0 + options.hallway_width_m, res);
  const double top_y0 = hall_y1 + t;
  const double top_y1 = snap(top_y0 + top_depth_m, res);
  layout.depth_m = top_y1;

  const double living_x1 = snap(width_m * living_fraction, res);
  layout.rooms.push_back({"living_room", {0.0, 0.0, living_x1, bottom_depth_m}, {}, {}});
  layout.rooms.push_back({"kitchen", {living_x1 + t, 0.0, width_m, bottom_depth_m}, {}, {}});
  layout.rooms.push_back({"hallway", {0.0, hall_y0, width_m, hall_y1}, {}, {}});
  // Top band: bathroom then bedrooms, split by weights.
  double x = 0.0;
  layout.rooms.push_back({"bathroom", {0.0, top_y0, bathroom_width_m, top_y1}, {}, {}});
  x = bathroom_width_m + t;
  double weight_sum = 0.0;
  for (int i = 0; i < bedrooms; ++i) weight_sum += top_weights[i];
  const double available = width_m - x - t * (bedrooms - 1);
  for (int i = 0; i < bedrooms; ++i) {
    const double x1 =
        i + 1 == bedrooms ? width_m : snap(x + available * top_weights[i] / weight_sum, res);
    layout.rooms.push_back({"bedroom", {x, top_y0, x1, top_y1}, {}, {}});
    x = x1 + t;
  }

  const double approach = 1.0;  // kept free in front of a door
  const auto add_door_horizontal = [&](Room& room, double wall_y0, bool room_below) {
    const double w =
        snap(door_random.uniform(options.door_min_width_m, options.door_max_width_m), res);
    const double lo = room.area.x0 + 0.3, hi = room.area.x1 - 0.3 - w;
    const double x0 = snap(
        hi > lo ? door_random.uniform(lo, hi) : room.area.x0 + 0.5 * (room.area.width() - w), res);
    layout.doors.push_back({x0, wall_y0, x0 + w, wall_y0 + t});
    const Rect keep = room_below
                          ? Rect{x0 - 0.2, wall_y0 - approach, x0 + w + 0.2, wall_y0}
                          : Rect{x0 - 0.2, wall_y0 + t, x0 + w + 0.2, wall_y0 + t + approach};
    room.keep_out.push_back(keep);
    Room& hall = layout.rooms[2];
    hall.keep_out.push_back(room_below
                                ? Rect{x0 - 0.2, wall_y0 + t, x0 + w + 0.2, wall_y0 + t + approach}
                                : Rect{x0 - 0.2, wall_y0 - approach, x0 + w + 0.2, wall_y0});
  };
  for (std::size_t i = 0; i < layout.rooms.size(); ++i) {
    Room& room = layout.rooms[i];
    if (room.kind == "hallway") continue;
    if (room.area.y1 <= bottom_depth_m + 1e-9) {
      add_door_horizontal(room, bottom_depth_m, true);
    } else {
      add_door_horizontal(room, hall_y1, false);
    }
  }
  // A second way between living room and kitchen through their shared wall: a loop in the home.
  {
    const double w =
        snap(door_random.uniform(options.door_min_width_m, options.door_max_width_m), res);
    const double lo = 0.3, hi = bottom_depth_m - 0.3 - w;
    const double y0 = snap(door_random.uniform(lo, hi), res);
    layout.doors.push_back({living_x1, y0, living_x1 + t, y0 + w});
    layout.rooms[0].keep_out.push_back({living_x1 - approach, y0 - 0.2, living_x1, y0 + w + 0.2});
    layout.rooms[1].keep_out.push_back(
        {living_x1 + t, y0 - 0.2, living_x1 + t + approach, y0 + w + 0.2});
  }
  return layout;
}

void fill_rect(World& world, const Rect& r, std::uint8_t value) {
  fill_box(world, {r.x0, r.y0}, {r.x1, r.y1}, value);
}

// The raster of a layout: its cells, before anything is allocated. Legal options can ask for
// more than a world may have (1000 m^2 of a narrow house at 0.01 m is about 30 M cells).
Status raster_size(const Layout& layout, const HomeGeneratorOptions& options, std::uint64_t seed,
                   int& width, int& height) {
  const double t = options.wall_thickness_m;
  const double margin = options.outside_margin_m;
  const double columns =
      std::ceil((layout.width_m + 2 * (t + margin)) / options.resolution_m - 1e-9);
  const double rows = std::ceil((layout.depth_m + 2 * (t + margin)) / options.resolution_m - 1e-9);
  if (!(columns * rows <= static_cast<double>(kMaxWorldCells)))
    return Status::error("generate_home(seed " + std::to_string(seed) + "): a " +
                         std::to_string(static_cast<long long>(columns)) + " x " +
                         std::to_string(static_cast<long long>(rows)) +
                         " raster is more than the " + std::to_string(kMaxWorldCells) +
                         " cells a world may have (resolution_m " +
                         std::to_string(options.resolution_m) + ", max_area_m2 " +
                         std::to_string(options.max_area_m2) + ")");
  width = static_cast<int>(columns);
  height = static_cast<int>(rows);
  return Status::ok();
}

void rasterize(const Layout& layout, const HomeGeneratorOptions& options, World& world) {
  const double t = options.wall_thickness_m;
  const double margin = options.outside_margin_m;
  world.resolution_m = options.resolution_m;
  world.origin = {-t - margin, -t - margin};
  world.width =
      static_cast<int>(std::ceil((layout.width_m + 2 * (t + margin)) / world.resolution_m - 1e-9));
  world.height =
      static_cast<int>(std::ceil((layout.depth_m + 2 * (t + margin)) / world.resolution_m - 1e-9));
  world.occupied.assign(static_cast<std::size_t>(world.width) * world.height, 1);
  for (const auto& room : layout.rooms) fill_rect(world, room.area, 0);
  for (const auto& door : layout.doors) fill_rect(world, door, 0);
  for (const auto& room : layout.rooms)
    for (const auto& f : room.furniture) fill_rect(world, f, 1);
  world.rooms.clear();
  for (const auto& room : layout.rooms)
    world.rooms.push_back({room.kind, {room.area.x0, room.area.y0}, {room.area.x1, room.area.y1}});
}

// Flood fill over cells whose clearance admits the robot; marks reached cells.
void reachable_cells(const World& world, double radius_m, const Point2& from,
                     std::vector<std::uint8_t>& reached) {
  reached.assign(world.occupied.size(), 0);
  int column = 0, row = 0;
  world.cell_of(from, column, row);
  if (!world.in_bounds(column, row)) return;
  const double need = radius_m + 0.5 * world.resolution_m;
  std::vector<std::size_t> stack;
  const std::size_t start = world.index(column, row);
  if (world.clearance_m[start] < need) return;
  reached[start] = 1;
  stack.push_back(start);
  while (!stack.empty()) {
    const std::size_t i = stack.back();
    stack.pop_back();
    const int c = static_cast<int>(i % world.width), r = static_cast<int>(i / world.width);
    const int dc[4] = {1, -1, 0, 0}, dr[4] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int nc = c + dc[k], nr = r + dr[k];
      if (!world.in_bounds(nc, nr)) continue;
      const std::size_t j = world.index(nc, nr);
      if (reached[j] || world.clearance_m[j] < need) continue;
      reached[j] = 1;
      stack.push_back(j);
    }
  }
}

}  // namespace

Status generate_home(std::uint64_t seed, const HomeGeneratorOptions& options, World& out) {
  Status status = options.validate();
  if (!status) return status;
  Random shape(derive_seed(seed, 100));
  const double span = options.max_area_m2 - options.min_area_m2;
  const double target_m2 =
      shape.uniform(options.min_area_m2 + 0.08 * span, options.max_area_m2 - 0.08 * span);
  const double root = std::sqrt(target_m2);
  const double res = options.resolution_m;
  const double bottom_depth =
      snap(std::min(7.0, std::max(3.2, root * shape.uniform(0.34, 0.44))), res);
  const double top_depth =
      snap(std::min(5.5, std::max(2.8, root * shape.uniform(0.28, 0.36))), res);
  const double living_fraction = shape.uniform(0.5, 0.62);
  const double bathroom_width = snap(shape.uniform(1.8, 2.6), res);
  int bedrooms = static_cast<int>(std::floor(target_m2 / 75.0 + shape.uniform(0.3, 1.0)));
  bedrooms = std::max(1, std::min(4, bedrooms));
  std::vector<double> weights(4);
  for (auto& w : weights) w = shape.uniform(0.8, 1.2);
  const std::uint64_t detail_seed = derive_seed(seed, 101);
  const std::uint64_t start_seed = derive_seed(seed, 102);

  const double t = options.wall_thickness_m;
  const double house_depth = bottom_depth + top_depth + options.hallway_width_m + 2 * t;
  double width = snap(target_m2 / 0.85 / house_depth, res);
  World world;
  Layout layout;
  for (int iteration = 0; iteration < 10; ++iteration) {
    // Bedrooms narrower than 2.6 m do not fit a bed with a passage: drop one.
    int rooms_top = bedrooms;
    while (rooms_top > 1 && (width - bathroom_width - t * rooms_top) / rooms_top < 2.6) --rooms_top;
    Random detail(detail_seed);
    layout = make_layout(width, bottom_depth, top_depth, living_fraction, rooms_top, weights,
                         bathroom_width, options, detail);
    for (auto& room : layout.rooms) furnish(room, options, detail);
    int columns = 0, rows = 0;
    status = raster_size(layout, options, seed, columns, rows);
    if (!status) return status;
    rasterize(layout, options, world);
    const double area = world.free_area_m2();
    if (std::abs(area - target_m2) < 0.01 * target_m2) break;
    width = snap(width * target_m2 / area, res);
  }
  world.name = "home-" + std::to_string(seed);
  world.compute_clearance();

  // Start: a random living-room cell with the required clearance.
  const Room& living = layout.rooms[0];
  std::vector<std::size_t> candidates;
  for (int row = 0; row < world.height; ++row) {
    for (int column = 0; column < world.width; ++column) {
      const Point2 c = world.center_of(column, row);
      if (c.x <= living.area.x0 || c.x >= living.area.x1 || c.y <= living.area.y0 ||
          c.y >= living.area.y1)
        continue;
      if (world.clearance_m[world.index(column, row)] >= options.start_clearance_m + 0.5 * res)
        candidates.push_back(world.index(column, row));
    }
  }
  if (candidates.empty())
    return Status::error("generate_home(seed " + std::to_string(seed) +
                         "): no living-room cell with start clearance " +
                         std::to_string(options.start_clearance_m) + " m");
  Random start_random(start_seed);
  const std::size_t chosen = candidates[start_random.below(candidates.size())];
  const Point2 start = world.center_of(static_cast<int>(chosen % world.width),
                                       static_cast<int>(chosen / world.width));
  world.start = {start.x, start.y, wrap_angle(start_random.uniform(-kPi, kPi))};

  // Every room must be reachable; a room whose furniture cut it off is emptied (rare).
  std::vector<std::uint8_t> reached;
  for (int pass = 0; pass < 2; ++pass) {
    reachable_cells(world, options.robot_radius_m, world.start.position(), reached);
    bool changed = false;
    for (auto& room : layout.rooms) {
      std::size_t hits = 0;
      for (int row = 0; row < world.height && hits == 0; ++row) {
        for (int column = 0; column < world.width; ++column) {
          const Point2 c = world.center_of(column, row);
          if (c.x > room.area.x0 && c.x < room.area.x1 && c.y > room.area.y0 &&
              c.y < room.area.y1 && reached[world.index(column, row)]) {
            ++hits;
            break;
          }
        }
      }
      if (hits == 0) {
        if (pass == 1 || room.furniture.empty())
          return Status::error("generate_home(seed " + std::to_string(seed) + "): " + room.kind +
                               " is not reachable from the start");
        room.furniture.clear();
        changed = true;
      }
    }
    if (!changed) break;
    const Pose2 keep_start = world.start;
    rasterize(layout, options, world);
    world.name = "home-" + std::to_string(seed);
    world.start = keep_start;
    world.compute_clearance();
  }
  const double area = world.free_area_m2();
  if (area < options.min_area_m2 || area > options.max_area_m2)
    return Status::error("generate_home(seed " + std::to_string(seed) + "): free area " +
                         std::to_string(area) + " m^2 outside [" +
                         std::to_string(options.min_area_m2) + ", " +
                         std::to_string(options.max_area_m2) + "] m^2");
  out = std::move(world);
  return Status::ok();
}

}  // namespace sae::sim
