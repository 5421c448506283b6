#include "algos/map_file/section_framing.hpp"

#include <algorithm>
#include <cstdio>

#include "algos/map_file/crc32.hpp"
#include "algos/map_file/map_format.hpp"

namespace sae::algos::map_file::detail {

std::string tag_name(std::uint32_t tag) {
  std::string name;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((tag >> (8 * i)) & 0xFFu);
    if (c < 0x21 || c > 0x7E) {
      char hex[16];
      std::snprintf(hex, sizeof hex, "0x%08X", static_cast<unsigned>(tag));
      return hex;
    }
    name += c;
  }
  return name;
}

std::string hex32(std::uint32_t v) {
  char hex[16];
  std::snprintf(hex, sizeof hex, "0x%08X", static_cast<unsigned>(v));
  return hex;
}

std::size_t begin_section(ByteWriter& w, std::uint32_t tag) {
  const std::size_t start = w.size();
  w.u32(tag);
  w.u64(0);  // payload length, patched by end_section()
  return start;
}

void end_section(ByteWriter& w, std::vector<std::uint8_t>& data, std::size_t start) {
  w.patch_u64(start + 4, w.size() - start - kSectionHeaderBytes);
  w.u32(crc32(data.data() + start, w.size() - start));
}

Status SectionReader::error_at(std::size_t offset, const std::string& what) const {
  return Status::error("byte " + std::to_string(offset) + ": section " + tag_name(tag_) + ": " +
                       what);
}

Status SectionReader::expect_remaining(std::size_t bytes, const std::string& what) const {
  if (remaining() == bytes) return Status::ok();
  return error(what + " need " + std::to_string(bytes) + " bytes, the section holds " +
               std::to_string(remaining()));
}

Status capacity_error(const SectionReader& s, std::size_t offset, std::uint64_t count,
                      const char* what, const char* capacity_name, std::size_t capacity) {
  return s.error_at(offset, std::to_string(count) + " " + what + " exceed the capacity " +
                                capacity_name + " (" + std::to_string(capacity) + ")");
}

Status crc_of(MapBytes& bytes, std::size_t begin, std::size_t end, std::uint32_t& crc) {
  constexpr std::size_t kWindowBytes = 65536;
  crc = 0;
  for (std::size_t at = begin; at < end;) {
    const std::size_t n = std::min(kWindowBytes, end - at);
    ByteReader r;
    if (const Status s = bytes.window(at, n, r); !s) return s;
    std::uint8_t piece[4096];
    for (std::size_t done = 0; done < n;) {
      const std::size_t m = std::min(sizeof piece, n - done);
      r.bytes(piece, m);
      crc = crc32(piece, m, crc);
      done += m;
    }
    at += n;
  }
  return Status::ok();
}

}  // namespace sae::algos::map_file::detail
