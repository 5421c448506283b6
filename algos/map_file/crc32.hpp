#pragma once
// The checksum of every saved-map section.
#include <cstddef>
#include <cstdint>

namespace sae::algos::map_file {

// CRC-32 as zlib's crc32() computes it (reflected polynomial 0xEDB88320), continuing from `crc`.
std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc = 0);

}  // namespace sae::algos::map_file
