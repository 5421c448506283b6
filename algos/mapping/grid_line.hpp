#pragma once
// Bresenham's line between two grid cells, walked one cell at a time: the one line walk of the
// map code (the scan's ray through the occupancy grid, the viewpoints' line of sight). Integer
// steps only, so every caller visits the same cells on every machine.
#include <cstdlib>

#include "algos/mapping/grid_geometry.hpp"

namespace sae::algos {

class GridLine {
 public:
  GridLine(CellIndex from, CellIndex to)
      : x_(from.x),
        y_(from.y),
        end_(to),
        dx_(std::abs(to.x - from.x)),
        dy_(-std::abs(to.y - from.y)),
        sx_(from.x < to.x ? 1 : -1),
        sy_(from.y < to.y ? 1 : -1),
        err_(dx_ + dy_) {}

  CellIndex cell() const { return {x_, y_}; }
  bool at_end() const { return x_ == end_.x && y_ == end_.y; }
  // One cell on toward the end (diagonal steps included).
  void step() {
    const int e2 = 2 * err_;
    if (e2 >= dy_) {
      err_ += dy_;
      x_ += sx_;
    }
    if (e2 <= dx_) {
      err_ += dx_;
      y_ += sy_;
    }
  }

 private:
  int x_, y_;
  CellIndex end_;
  int dx_, dy_, sx_, sy_, err_;
};

}  // namespace sae::algos
