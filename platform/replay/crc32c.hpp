#pragma once
// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78), the checksum of every log record. Table
// driven in portable C++ so every platform computes the same value; the check value of the ASCII
// bytes "123456789" is 0xE3069283.
#include <cstddef>
#include <cstdint>

namespace sae::replay {

// Continues a CRC: crc32c_update(crc32c_update(0, a), b) == crc32c of a followed by b.
std::uint32_t crc32c_update(std::uint32_t crc, const void* data, std::size_t size);
inline std::uint32_t crc32c(const void* data, std::size_t size) {
  return crc32c_update(0, data, size);
}

}  // namespace sae::replay
