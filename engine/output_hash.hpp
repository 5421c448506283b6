#pragma once
// The determinism fingerprint: a 64-bit hash folded over every drive command and every world
// snapshot. Two runs with the same inputs and seed must end with the same value.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "algos/mapping/occupancy_grid.hpp"

namespace sae::engine {

class OutputHash {
 public:
  void add_u64(std::uint64_t word) {
    // FNV-1a style over 64-bit words with a final avalanche per word: fast enough to fold a whole
    // grid snapshot at the snapshot rate.
    state_ ^= word;
    state_ *= 0x100000001B3ull;
    state_ ^= state_ >> 29;
  }
  void add_double(double value) {
    std::uint64_t bits;
    std::memcpy(&bits, &value, sizeof bits);
    add_u64(bits);
  }
  void add_floats(const float* values, std::size_t count) {
    std::size_t i = 0;
    for (; i + 2 <= count; i += 2) {
      std::uint64_t bits;
      std::memcpy(&bits, values + i, sizeof bits);
      add_u64(bits);
    }
    if (i < count) {
      std::uint32_t bits;
      std::memcpy(&bits, values + i, sizeof bits);
      add_u64(bits);
    }
  }
  // The box's corners, then its cells row by row. Returns the cells folded (work units).
  std::size_t add_cells(const algos::OccupancyGrid& grid, const algos::CellBox& box) {
    if (box.empty()) return 0;
    add_u64((static_cast<std::uint64_t>(box.min_x) << 32) | static_cast<std::uint32_t>(box.min_y));
    add_u64((static_cast<std::uint64_t>(box.max_x) << 32) | static_cast<std::uint32_t>(box.max_y));
    const auto row_cells = static_cast<std::size_t>(box.max_x - box.min_x + 1);
    for (int y = box.min_y; y <= box.max_y; ++y)
      add_floats(grid.cells().data() + grid.index({box.min_x, y}), row_cells);
    return row_cells * static_cast<std::size_t>(box.max_y - box.min_y + 1);
  }
  std::uint64_t value() const { return state_; }

 private:
  std::uint64_t state_ = 0xCBF29CE484222325ull;
};

}  // namespace sae::engine
