#pragma once
// The saved-map layout (algos/map_file/map_format.hpp) as the harnesses need it: every section's
// CRC-32 recomputed, so that mutated payloads reach the section parsers instead of stopping at the
// checksum.
#include <cstdint>
#include <vector>

#include "algos/map_file/crc32.hpp"

namespace sae::fuzz {

inline std::uint64_t read_le(const std::vector<std::uint8_t>& b, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = v << 8 | b[at + static_cast<std::size_t>(i)];
  return v;
}

// The saved-map layout (algos/map_file/map_format.hpp): "SAEMAP", u32 version, u32 section count,
// then per section u32 tag, u64 payload length, the payload and a CRC-32 over tag, length and
// payload, all little-endian. Rewrites each CRC that fits inside the buffer; stops at the first
// section that does not (the reader refuses the file there anyway).
inline void recompute_section_crcs(std::vector<std::uint8_t>& b) {
  constexpr std::size_t kHeaderBytes = 6 + 4 + 4, kSectionHeaderBytes = 4 + 8, kCrcBytes = 4;
  if (b.size() < kHeaderBytes) return;
  const std::uint64_t sections = read_le(b, 10, 4);
  std::size_t at = kHeaderBytes;
  for (std::uint64_t i = 0; i < sections; ++i) {
    if (b.size() - at < kSectionHeaderBytes) return;
    const std::uint64_t length = read_le(b, at + 4, 8);
    const std::size_t payload = at + kSectionHeaderBytes;
    if (length > b.size() - payload || b.size() - payload - length < kCrcBytes) return;
    const std::size_t end = payload + static_cast<std::size_t>(length);
    const std::uint32_t crc = algos::map_file::crc32(b.data() + at, end - at);
    for (std::size_t k = 0; k < kCrcBytes; ++k)
      b[end + k] = static_cast<std::uint8_t>(crc >> (8 * k));
    at = end + kCrcBytes;
  }
}

}  // namespace sae::fuzz
