#pragma once
// Ground-truth worlds for the desktop simulation: a binary obstacle raster in the world frame plus
// a start pose. A World is never handed to the engine; only SimBackend and scoring tools read it.
#include <cstdint>
#include <string>
#include <vector>

#include "hal/support/pose2.hpp"
#include "hal/support/status.hpp"

namespace sae::sim {

// An axis-aligned labelled region of a generated home (for tests and scoring; loaded maps have
// none).
struct RoomRegion {
  std::string kind;  // "living_room", "kitchen", "bedroom", "bathroom", "hallway"
  Point2 min;        // world frame, metres
  Point2 max;
};

// The most cells a world's raster may have: 16 M (4000 x 4000, 200 m x 200 m at 0.05 m), about
// ten times the largest shared map (nav2_warehouse, 1.7 M). A world of this size costs the
// simulator about 0.55 GB and 13 s before the first tick on this machine (the clearance transform
// alone holds 12 bytes a cell); a larger raster is refused by every loader, the generator and
// validate(), instead of running for minutes or exhausting the memory of a 2 GB machine.
constexpr std::uint64_t kMaxWorldCells = 16000000;

struct World {
  std::string name;
  double resolution_m = 0.05;  // truth raster cell size
  int width = 0;               // cells along x
  int height = 0;              // cells along y
  // World-frame position of the outer (lower-left) corner of cell (0,0).
  Point2 origin;
  // Row-major, row 0 = bottom (y up); 1 = obstacle, 0 = free.
  std::vector<std::uint8_t> occupied;
  Pose2 start;  // start pose in the world frame (free, with clearance)
  std::vector<RoomRegion> rooms;
  // Exact Euclidean distance (metres) from each cell centre to the nearest obstacle cell centre
  // (0 on obstacles); filled by compute_clearance(). Cells beyond the raster count as obstacles.
  std::vector<float> clearance_m;

  bool in_bounds(int column, int row) const {
    return column >= 0 && row >= 0 && column < width && row < height;
  }
  std::size_t index(int column, int row) const {
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(width) +
           static_cast<std::size_t>(column);
  }
  // Cell containing p (may be out of bounds; check in_bounds).
  void cell_of(const Point2& p, int& column, int& row) const;
  Point2 center_of(int column, int row) const;
  // Out-of-bounds cells are obstacles.
  bool occupied_cell(int column, int row) const {
    return !in_bounds(column, row) || occupied[index(column, row)] != 0;
  }
  bool occupied_at(const Point2& p) const;
  // Clearance of the cell containing p (0 outside the raster). Needs compute_clearance().
  double clearance_at(const Point2& p) const;
  // Exact distance from p to the nearest obstacle cell (as a square), searched up to
  // search_radius_m; returns search_radius_m when nothing is closer. Work: O((r/res)^2) cells.
  double distance_to_obstacle_m(const Point2& p, double search_radius_m) const;
  // Same, and the nearest obstacle point (p itself when nothing is within the radius).
  double nearest_obstacle_m(const Point2& p, double search_radius_m, Point2& nearest) const;
  double free_area_m2() const;
  std::size_t free_cells() const;
  // Fills clearance_m (exact Euclidean distance transform, Felzenszwalb-Huttenlocher).
  void compute_clearance();
  // Checks sizes, resolution, and that the start is free.
  Status validate() const;
};

// ROS map_server map (YAML + PGM P5/P2). Unknown pixels become obstacles.
Status load_ros_map(const std::string& yaml_path, World& out);
// HouseExpo JSON floor plan ({"verts": [[x,y],...], ...} in metres): polygon interior is free.
Status load_houseexpo(const std::string& json_path, double resolution_m, World& out);
// Same, from text already in memory (`source_name` is used in error messages).
Status parse_houseexpo(const std::string& text, const std::string& source_name, double resolution_m,
                       World& out);

struct HomeGeneratorOptions {
  double min_area_m2 = 90.0;   // free floor area lower bound (furniture excluded)
  double max_area_m2 = 280.0;  // free floor area upper bound
  double resolution_m = 0.05;  // truth raster cell size
  double wall_thickness_m = 0.1;
  double door_min_width_m = 0.8;
  double door_max_width_m = 0.9;
  double hallway_width_m = 1.2;
  double min_passage_m = 0.6;      // smallest gap left between furniture and walls/furniture
  double robot_radius_m = 0.17;    // used for the reachability check
  double start_clearance_m = 0.5;  // free distance around the start pose
  double outside_margin_m = 0.5;   // obstacle band around the outer walls
  int max_furniture_per_room = 4;
  Status validate() const;
};

// Seeded, deterministic procedural home. generate_home(1, {}) is the product's default world.
Status generate_home(std::uint64_t seed, const HomeGeneratorOptions& options, World& out);

// A rectangular room: interior [0, interior_width_m) x [0, interior_height_m) is free, surrounded
// by walls wall_m thick (cell-aligned when the sizes are multiples of resolution_m). The start is
// the interior centre facing +x. For tests and tools.
World make_rectangle_room(double interior_width_m, double interior_height_m, double resolution_m,
                          double wall_m);
// Sets the cells whose centres lie in [min.x, max.x) x [min.y, max.y) to `value` (1 obstacle,
// 0 free). Invalidates clearance_m (recompute it).
void fill_box(World& world, const Point2& min, const Point2& max, std::uint8_t value);

// Dispatches by extension: .yaml/.yml -> ROS map, .json -> HouseExpo (at 0.05 m),
// "generated:<seed>" -> generate_home(seed, {}).
Status load_world(const std::string& path, World& out);

}  // namespace sae::sim
