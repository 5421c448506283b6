#pragma once
// A ray through the world raster, one cell at a time (Amanatides and Woo's traversal, in cell
// units): the simulator's one ray walk, which the depth sensor's ray cast and the stereo
// renderer's column cast both take. It is not the map code's line walk
// (algos/mapping/grid_line.hpp, integer Bresenham between two cells): a sensor model needs the ray
// parameter at each cell face the ray crosses, to give a range, a depth and the face it hit, and
// nothing on the engine side does, so it lives with the world it walks.
#include <cmath>
#include <limits>

#include "platform/sim/world.hpp"

namespace sae::sim {

class WorldRay {
 public:
  // From `from` (world frame, m) along (dir_x, dir_y). The ray parameter t is in cells: t times
  // world.resolution_m is the distance from `from` in units of the direction's length.
  WorldRay(const World& world, const Point2& from, double dir_x, double dir_y)
      : step_x_(dir_x > 0 ? 1 : -1), step_y_(dir_y > 0 ? 1 : -1) {
    const double res = world.resolution_m;
    const double gx = (from.x - world.origin.x) / res, gy = (from.y - world.origin.y) / res;
    column_ = static_cast<int>(std::floor(gx));
    row_ = static_cast<int>(std::floor(gy));
    const double inf = std::numeric_limits<double>::infinity();
    delta_x_ = dir_x != 0.0 ? std::abs(1.0 / dir_x) : inf;
    delta_y_ = dir_y != 0.0 ? std::abs(1.0 / dir_y) : inf;
    t_x_ = dir_x != 0.0 ? (dir_x > 0 ? (column_ + 1 - gx) : (gx - column_)) * delta_x_ : inf;
    t_y_ = dir_y != 0.0 ? (dir_y > 0 ? (row_ + 1 - gy) : (gy - row_)) * delta_y_ : inf;
  }

  // The cell the ray is in (may be outside the raster: check World::in_bounds).
  int column() const { return column_; }
  int row() const { return row_; }
  // The direction's sign along each axis, as a cell step (+1 or -1).
  int step_x() const { return step_x_; }
  int step_y() const { return step_y_; }
  // Whether the last step() crossed a face normal to x (into the next column), not to y.
  bool crossed_x() const { return crossed_x_; }

  // Crosses the nearer cell face into the next cell; returns the ray parameter at that face.
  double step() {
    double t = 0.0;
    if (t_x_ < t_y_) {
      t = t_x_;
      column_ += step_x_;
      t_x_ += delta_x_;
      crossed_x_ = true;
    } else {
      t = t_y_;
      row_ += step_y_;
      t_y_ += delta_y_;
      crossed_x_ = false;
    }
    return t;
  }

 private:
  int column_ = 0, row_ = 0;
  int step_x_, step_y_;
  double delta_x_ = 0.0, delta_y_ = 0.0;
  double t_x_ = 0.0, t_y_ = 0.0;
  bool crossed_x_ = false;
};

}  // namespace sae::sim
