#pragma once
// The determinism fingerprint: a 64-bit hash folded over every drive command and every world
// snapshot. Two runs with the same inputs and seed must end with the same value.
#include <cstddef>
#include <cstdint>
#include <cstring>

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
  std::uint64_t value() const { return state_; }

 private:
  std::uint64_t state_ = 0xCBF29CE484222325ull;
};

}  // namespace sae::engine
