#pragma once
// The recorder's ring: a byte ring reserved once at start-up that HAL wrappers write encoded
// records into during the tick (copies only: no allocation, no I/O, never blocking), and that a
// writer drains to the log file between ticks. A record that does not fit is dropped whole and
// counted; the next record that fits is preceded by one `dropped` record with the count, so a
// replay knows where the log has a gap.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include "hal/support/status.hpp"
#include "platform/replay/crc32c.hpp"
#include "platform/replay/log_format.hpp"

namespace sae::replay {

class RecordRing {
 public:
  // Start-up only.
  Status reserve(std::size_t capacity_bytes);
  std::size_t capacity_bytes() const { return buffer_.size(); }
  std::size_t used_bytes() const { return used_; }
  std::uint64_t dropped_records() const { return dropped_records_total_; }

  // Encodes one record into the ring; false when it was dropped for want of room.
  template <class R>
  bool write(R& record) {
    const std::size_t payload = payload_size(record);
    const std::size_t total = kRecordHeaderBytes + payload + kRecordTrailerBytes;
    const std::size_t marker = pending_records_ > 0 ? kDroppedRecordBytes : 0;
    if (payload > kMaxPayloadBytes || total + marker > buffer_.size() - used_) {
      ++pending_records_;
      pending_bytes_ += total;
      ++dropped_records_total_;
      return false;
    }
    if (pending_records_ > 0) {
      DroppedRecord dropped{pending_records_, pending_bytes_};
      encode(dropped, payload_size(dropped));
      pending_records_ = 0;
      pending_bytes_ = 0;
    }
    encode(record, payload);
    return true;
  }

  // Between ticks: appends everything in the ring to `file` and empties the ring.
  Status drain_to(std::FILE* file);
  // The same into memory (tests and tools; allocates).
  void drain_to(std::vector<std::uint8_t>& out);

  // The bytes a dropped marker takes.
  static std::size_t dropped_record_bytes() { return kDroppedRecordBytes; }

 private:
  static constexpr std::size_t kDroppedRecordBytes = kRecordHeaderBytes + 16 + kRecordTrailerBytes;

  // Field by field, little-endian, with the running CRC.
  struct Encoder {
    static constexpr bool kSchema = false;
    RecordRing& ring;
    void word(std::uint64_t v, int n) {
      std::uint8_t b[8];
      for (int i = 0; i < n; ++i) b[i] = static_cast<std::uint8_t>(v >> (8 * i));
      ring.put(b, static_cast<std::size_t>(n));
    }
    void u8(const char*, std::uint8_t& v) { word(v, 1); }
    void u32(const char*, std::uint32_t& v) { word(v, 4); }
    void i32(const char*, std::int32_t& v) { word(static_cast<std::uint32_t>(v), 4); }
    void u64(const char*, std::uint64_t& v) { word(v, 8); }
    void i64(const char*, std::int64_t& v) { word(static_cast<std::uint64_t>(v), 8); }
    void f64(const char*, double& v) {
      std::uint64_t bits = 0;
      std::memcpy(&bits, &v, 8);
      word(bits, 8);
    }
    void text(const char*, std::string& s) {
      word(s.size(), 4);
      ring.put(s.data(), s.size());
    }
    void points(const char*, std::vector<Point2>& p) {
      word(p.size(), 4);
      for (Point2& q : p) {
        f64("x", q.x);
        f64("y", q.y);
      }
    }
    void floats(const char*, std::vector<float>& values, std::size_t count) {
      word(count, 4);
      for (std::size_t i = 0; i < count; ++i) {
        std::uint32_t bits = 0;
        std::memcpy(&bits, &values[i], 4);
        word(bits, 4);
      }
    }
    void bytes(const char*, std::vector<std::uint8_t>& values, std::size_t count) {
      word(count, 4);
      ring.put(values.data(), count);
    }
    void imu_samples(const char*, hal::ImuSample* samples, std::uint32_t& count, std::size_t) {
      word(count, 4);
      for (std::uint32_t i = 0; i < count; ++i) visit_imu_sample(*this, samples[i]);
    }
  };

  template <class R>
  void encode(R& record, std::size_t payload) {
    std::uint8_t header[kRecordHeaderBytes];
    const auto type = static_cast<std::uint16_t>(type_of(record));
    const auto length = static_cast<std::uint32_t>(payload);
    header[0] = static_cast<std::uint8_t>(type);
    header[1] = static_cast<std::uint8_t>(type >> 8);
    for (int i = 0; i < 4; ++i) header[4 + i] = static_cast<std::uint8_t>(length >> (8 * i));
    const std::uint8_t checked[6] = {header[0], header[1], header[4],
                                     header[5], header[6], header[7]};
    const std::uint32_t check = crc32c(checked, 6);
    header[2] = static_cast<std::uint8_t>(check);
    header[3] = static_cast<std::uint8_t>(check >> 8);
    crc_ = 0;
    put(header, kRecordHeaderBytes);
    Encoder encoder{*this};
    visit(encoder, record);
    const std::uint32_t crc = crc_;
    std::uint8_t trailer[4];
    for (int i = 0; i < 4; ++i) trailer[i] = static_cast<std::uint8_t>(crc >> (8 * i));
    put(trailer, 4);
  }
  void put(const void* data, std::size_t size);

  std::vector<std::uint8_t> buffer_;
  std::size_t head_ = 0;  // next byte written
  std::size_t used_ = 0;
  std::uint32_t crc_ = 0;
  std::uint64_t pending_records_ = 0, pending_bytes_ = 0;
  std::uint64_t dropped_records_total_ = 0;
};

}  // namespace sae::replay
