#include "platform/qcs605/iio_scan.hpp"

#include <algorithm>
#include <cstdio>

namespace sae::qcs605 {

Status parse_iio_type(const std::string& text, IioChannelType& type) {
  const auto bad = [&](const char* why) {
    return Status::error("scan element type '" + text + "': " + why);
  };
  std::string t = text;
  while (!t.empty() && (t.back() == '\n' || t.back() == ' ')) t.pop_back();
  if (t.size() < 3 || t[2] != ':') return bad("expected 'le:' or 'be:' first");
  const std::string endian = t.substr(0, 2);
  if (endian != "le" && endian != "be") return bad("endianness is neither le nor be");
  type.big_endian = endian == "be";
  if (t.size() < 4 || (t[3] != 's' && t[3] != 'u')) return bad("expected s or u after ':'");
  type.is_signed = t[3] == 's';
  unsigned bits = 0, storage = 0, repeat = 1, shift = 0;
  int used = 0;
  const char* rest = t.c_str() + 4;
  if (std::sscanf(rest, "%u/%u%n", &bits, &storage, &used) != 2)
    return bad("expected BITS/STORAGE");
  rest += used;
  if (*rest == 'X') {
    if (std::sscanf(rest, "X%u%n", &repeat, &used) != 1 || repeat == 0) return bad("bad repeat");
    rest += used;
  }
  if (std::sscanf(rest, ">>%u%n", &shift, &used) != 1) return bad("expected >>SHIFT");
  rest += used;
  if (*rest != '\0') return bad("unexpected text at the end");
  if (storage != 8 && storage != 16 && storage != 32 && storage != 64)
    return bad("storage bits are not 8, 16, 32 or 64");
  if (bits == 0 || bits + shift > storage) return bad("value bits plus shift exceed the storage");
  type.bits = static_cast<int>(bits);
  type.storage_bits = static_cast<int>(storage);
  type.shift = static_cast<int>(shift);
  type.repeat = static_cast<int>(repeat);
  return Status::ok();
}

std::size_t layout_iio_scan(std::vector<IioScanChannel>& channels) {
  std::sort(channels.begin(), channels.end(),
            [](const IioScanChannel& a, const IioScanChannel& b) { return a.index < b.index; });
  std::size_t bytes = 0, largest = 1;
  for (IioScanChannel& c : channels) {
    const std::size_t storage = static_cast<std::size_t>(c.type.storage_bits / 8);
    const std::size_t length = storage * static_cast<std::size_t>(c.type.repeat);
    // Each element starts at a multiple of its storage size.
    bytes = (bytes + storage - 1) / storage * storage;
    c.offset_bytes = bytes;
    bytes += length;
    largest = std::max(largest, storage);
  }
  return (bytes + largest - 1) / largest * largest;
}

std::int64_t decode_iio_element(const std::uint8_t* data, const IioChannelType& type) {
  const int storage_bytes = type.storage_bits / 8;
  std::uint64_t word = 0;
  for (int i = 0; i < storage_bytes; ++i) {
    const int significance = type.big_endian ? storage_bytes - 1 - i : i;
    word |= static_cast<std::uint64_t>(data[i]) << (8 * significance);
  }
  word >>= type.shift;
  if (type.bits < 64) {
    const std::uint64_t mask = (std::uint64_t{1} << type.bits) - 1u;
    word &= mask;
    if (type.is_signed && (word >> (type.bits - 1)) & 1u) word |= ~mask;
  }
  return static_cast<std::int64_t>(word);
}

}  // namespace sae::qcs605
