#pragma once
// Explicit little-endian encoding of fixed-width values into a byte buffer and back, for the
// binary files (saved maps, feature stores). Values are written field by field, never by copying
// a (padded, compiler-laid-out) struct, so a file reads the same on every platform. Writing
// appends to a std::vector and so allocates: start-up and shutdown only, never on the tick path.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

namespace sae {

class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::uint8_t>& out) : out_(out) {}

  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v) { put(v, 2); }
  void u32(std::uint32_t v) { put(v, 4); }
  void u64(std::uint64_t v) { put(v, 8); }
  void i16(std::int16_t v) { u16(static_cast<std::uint16_t>(v)); }
  void i32(std::int32_t v) { u32(static_cast<std::uint32_t>(v)); }
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void f32(float v) {
    std::uint32_t bits = 0;
    std::memcpy(&bits, &v, 4);
    u32(bits);
  }
  void f64(double v) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, 8);
    u64(bits);
  }
  void bytes(const void* data, std::size_t n) {
    // Byte by byte: gcc 12 at -O3 reports a false stringop-overflow for vector::insert here.
    const auto* p = static_cast<const std::uint8_t*>(data);
    for (std::size_t i = 0; i < n; ++i) out_.push_back(p[i]);
  }
  // Overwrites 8 bytes already written at `offset` (a length known only after its payload).
  void patch_u64(std::size_t offset, std::uint64_t v) {
    for (std::size_t i = 0; i < 8; ++i) out_[offset + i] = static_cast<std::uint8_t>(v >> (8 * i));
  }
  std::size_t size() const { return out_.size(); }

 private:
  void put(std::uint64_t v, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  std::vector<std::uint8_t>& out_;
};

// Reads from data[offset, end). Every read returns false and leaves the offset unchanged when
// fewer bytes remain than it needs, so a truncated file is a defined outcome.
class ByteReader {
 public:
  ByteReader() : ByteReader(nullptr, 0) {}
  ByteReader(const std::uint8_t* data, std::size_t end, std::size_t offset = 0)
      : data_(data), end_(end), offset_(offset < end ? offset : end) {}
  // A reader over a piece of a larger file held in `bytes`: bytes[0, count) are the file's bytes
  // [first_offset, first_offset + count), and offset() counts from the file's start, so that an
  // error message names the same byte whether the file is read whole or a piece at a time.
  static ByteReader window(const std::uint8_t* bytes, std::size_t count, std::size_t first_offset) {
    ByteReader r(bytes, first_offset + count, first_offset);
    r.base_ = first_offset;
    return r;
  }

  std::size_t offset() const { return offset_; }
  std::size_t end() const { return end_; }
  std::size_t remaining() const { return end_ - offset_; }

  bool u8(std::uint8_t& v) {
    if (remaining() < 1) return false;
    v = data_[offset_ - base_];
    ++offset_;
    return true;
  }
  bool u16(std::uint16_t& v) {
    std::uint64_t w = 0;
    if (!get(w, 2)) return false;
    v = static_cast<std::uint16_t>(w);
    return true;
  }
  bool u32(std::uint32_t& v) {
    std::uint64_t w = 0;
    if (!get(w, 4)) return false;
    v = static_cast<std::uint32_t>(w);
    return true;
  }
  bool u64(std::uint64_t& v) { return get(v, 8); }
  bool i16(std::int16_t& v) {
    std::uint16_t w = 0;
    if (!u16(w)) return false;
    v = static_cast<std::int16_t>(w);
    return true;
  }
  bool i32(std::int32_t& v) {
    std::uint32_t w = 0;
    if (!u32(w)) return false;
    v = static_cast<std::int32_t>(w);
    return true;
  }
  bool i64(std::int64_t& v) {
    std::uint64_t w = 0;
    if (!u64(w)) return false;
    v = static_cast<std::int64_t>(w);
    return true;
  }
  bool f32(float& v) {
    std::uint32_t bits = 0;
    if (!u32(bits)) return false;
    std::memcpy(&v, &bits, 4);
    return true;
  }
  bool f64(double& v) {
    std::uint64_t bits = 0;
    if (!u64(bits)) return false;
    std::memcpy(&v, &bits, 8);
    return true;
  }
  bool bytes(void* out, std::size_t n) {
    if (remaining() < n) return false;
    if (n > 0) std::memcpy(out, data_ + (offset_ - base_), n);
    offset_ += n;
    return true;
  }
  bool skip(std::size_t n) {
    if (remaining() < n) return false;
    offset_ += n;
    return true;
  }

 private:
  bool get(std::uint64_t& v, std::size_t n) {
    if (remaining() < n) return false;
    v = 0;
    for (std::size_t i = n; i > 0; --i) v = (v << 8) | data_[offset_ - base_ + i - 1];
    offset_ += n;
    return true;
  }
  const std::uint8_t* data_;  // the byte at offset base_
  std::size_t end_;
  std::size_t offset_;
  std::size_t base_ = 0;
};

}  // namespace sae
