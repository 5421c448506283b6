#pragma once
// The shape of a row-major grid of square cells in the map frame: its size in cells, the cell
// edge and the map-frame position of the outer corner of cell (0, 0). The occupancy grid and the
// costmap built from it are both this shape, so a cell index means the same cell in either.
#include <cmath>
#include <cstddef>

#include "hal/support/pose2.hpp"

namespace sae::algos {

struct CellIndex {
  int x = 0;
  int y = 0;
  bool operator==(const CellIndex& o) const { return x == o.x && y == o.y; }
  bool operator!=(const CellIndex& o) const { return !(*this == o); }
};

// Inclusive cell rectangle; empty when min > max.
struct CellBox {
  int min_x = 0;
  int min_y = 0;
  int max_x = -1;
  int max_y = -1;
  bool empty() const { return min_x > max_x || min_y > max_y; }
  bool contains(CellIndex c) const {
    return c.x >= min_x && c.x <= max_x && c.y >= min_y && c.y <= max_y;
  }
  void include(CellIndex c) {
    if (empty()) {
      min_x = max_x = c.x;
      min_y = max_y = c.y;
      return;
    }
    min_x = c.x < min_x ? c.x : min_x;
    min_y = c.y < min_y ? c.y : min_y;
    max_x = c.x > max_x ? c.x : max_x;
    max_y = c.y > max_y ? c.y : max_y;
  }
  void include(const CellBox& other) {
    if (other.empty()) return;
    include(CellIndex{other.min_x, other.min_y});
    include(CellIndex{other.max_x, other.max_y});
  }
  CellBox expanded(int cells) const {
    if (empty()) return *this;
    return {min_x - cells, min_y - cells, max_x + cells, max_y + cells};
  }
};

// floor(cells) as an int. Far outside any grid (beyond 2^30 cells, or NaN) it saturates at
// +-2^30, still outside and with room to step a few cells without overflowing: casting such a
// double to int is undefined behaviour (fuzz_frontier_cost_ggs: a blacklist entry at -3.6e299 m).
inline int cell_coordinate(double cells) {
  constexpr double kLimit = 1073741824.0;
  const double f = std::floor(cells);
  if (!(f > -kLimit)) return -static_cast<int>(kLimit);
  if (f > kLimit) return static_cast<int>(kLimit);
  return static_cast<int>(f);
}

class GridGeometry {
 public:
  int width() const { return width_; }
  int height() const { return height_; }
  double resolution_m() const { return resolution_m_; }
  Point2 origin() const { return origin_; }

  bool contains(CellIndex c) const { return c.x >= 0 && c.y >= 0 && c.x < width_ && c.y < height_; }
  std::size_t index(CellIndex c) const {
    return static_cast<std::size_t>(c.y) * static_cast<std::size_t>(width_) +
           static_cast<std::size_t>(c.x);
  }
  CellIndex cell_of_index(std::size_t i) const {
    return {static_cast<int>(i % static_cast<std::size_t>(width_)),
            static_cast<int>(i / static_cast<std::size_t>(width_))};
  }
  // Cell containing a map-frame point (may lie outside the grid: check contains()).
  CellIndex cell_at(Point2 p) const {
    return {cell_coordinate((p.x - origin_.x) / resolution_m_),
            cell_coordinate((p.y - origin_.y) / resolution_m_)};
  }
  // Map-frame centre of a cell.
  Point2 center_of(CellIndex c) const {
    return {origin_.x + (c.x + 0.5) * resolution_m_, origin_.y + (c.y + 0.5) * resolution_m_};
  }

 protected:
  int width_ = 0;
  int height_ = 0;
  double resolution_m_ = 0.0;
  Point2 origin_;
};

}  // namespace sae::algos
