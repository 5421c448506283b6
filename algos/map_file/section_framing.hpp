#pragma once
// A saved-map section's frame (map_format.hpp): the writer's header and CRC trailer, the reader's
// view of one payload with errors that name the byte offset and the section, and the windowed CRC.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "algos/map_file/map_bytes.hpp"
#include "hal/support/byte_stream.hpp"
#include "hal/support/status.hpp"

namespace sae::algos::map_file::detail {

// "GRID", or the tag in hex when it is not four printable characters.
std::string tag_name(std::uint32_t tag);
std::string hex32(std::uint32_t v);

// Starts a section; returns the offset of its header for end_section().
std::size_t begin_section(ByteWriter& w, std::uint32_t tag);
// Patches the payload length into the header at `start` and appends the CRC.
void end_section(ByteWriter& w, std::vector<std::uint8_t>& data, std::size_t start);

// Reads one section's payload [begin, end) through windows of it; errors name the byte offset
// and the section. remaining() is the payload's, whatever the current window holds.
class SectionReader {
 public:
  SectionReader(std::size_t payload_begin, std::size_t payload_end, std::uint32_t tag)
      : in(nullptr, payload_begin, payload_begin), end_(payload_end), tag_(tag) {}

  Status window(MapBytes& bytes, std::size_t offset, std::size_t count) {
    return bytes.window(offset, count, in);
  }
  std::size_t remaining() const { return end_ - in.offset(); }
  Status error_at(std::size_t offset, const std::string& what) const;
  Status error(const std::string& what) const { return error_at(in.offset(), what); }
  // The payload must hold exactly `bytes` more bytes.
  Status expect_remaining(std::size_t bytes, const std::string& what) const;
  std::string section() const { return "section " + tag_name(tag_); }

  ByteReader in;

 private:
  std::size_t end_;
  std::uint32_t tag_;
};

// "<count> <what> exceed the capacity <capacity_name> (<capacity>)" at `offset`.
Status capacity_error(const SectionReader& s, std::size_t offset, std::uint64_t count,
                      const char* what, const char* capacity_name, std::size_t capacity);

// The CRC of bytes [begin, end), read through windows of 64 KiB.
Status crc_of(MapBytes& bytes, std::size_t begin, std::size_t end, std::uint32_t& crc);

}  // namespace sae::algos::map_file::detail
