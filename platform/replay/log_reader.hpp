#pragma once
// Reads a replay log held in memory: checks the header (magic, version, schema hash), walks every
// record checking its header check and CRC-32C, skips (and counts) record types it does not know,
// decodes the metadata, and indexes the per-tick records. A log cut off mid-record (a recorder
// that lost power) is not an error: the index ends at the last complete tick and truncated_at()
// gives the byte offset of the incomplete record. A record that fails its checks is an error that
// names the record, its byte offset and its tick.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "hal/support/byte_stream.hpp"
#include "hal/support/status.hpp"
#include "platform/replay/log_format.hpp"

namespace sae::replay {

struct LogEntry {
  std::uint16_t type = 0;
  std::uint32_t length = 0;  // payload bytes
  std::size_t offset = 0;    // of the record's first byte in the file
  std::size_t payload = 0;   // of its payload
  std::uint64_t tick = 0;    // the tick the record belongs to (1-based; 0: metadata)
  std::size_t index = 0;     // the record's number in the file (0-based, unknown ones counted)
};

class LogReader {
 public:
  // Indexes `bytes` (kept by the reader). `name` is used in messages (the file name).
  Status open(std::vector<std::uint8_t> bytes, const std::string& name);

  const LogMetadata& metadata() const { return metadata_; }
  // Known per-tick records, in file order, up to the end of the last complete tick (a gap or a
  // truncation ends the index early; see complete_ticks()).
  const std::vector<LogEntry>& entries() const { return entries_; }
  // tick_end_entry(t): position in entries() of tick t's end record (t in [1, complete_ticks()]).
  std::size_t tick_end_entry(std::uint64_t tick) const { return tick_ends_[tick - 1]; }
  std::uint64_t complete_ticks() const { return tick_ends_.size(); }
  // True when the log goes on after its last complete tick with nothing missing, i.e. the trailing
  // calls of the run (after its last tick) are all there.
  bool complete() const { return !truncated_ && dropped_at_tick_ == 0; }
  bool truncated() const { return truncated_; }
  std::size_t truncated_at() const { return truncated_at_; }
  std::uint64_t truncated_in_tick() const { return truncated_tick_; }
  // The tick in which the recorder first dropped records (0: none dropped).
  std::uint64_t dropped_at_tick() const { return dropped_at_tick_; }
  std::uint64_t dropped_records() const { return dropped_records_; }
  std::uint64_t unknown_records() const { return unknown_records_; }
  std::uint64_t schema() const { return schema_; }
  std::size_t size_bytes() const { return bytes_.size(); }
  const std::string& name() const { return name_; }

  // Decodes one entry's payload into `record` (whose pointers, for frames and IMU samples, point
  // at storage of the right size). The error names the record, its byte offset and its tick.
  template <class R>
  Status decode(const LogEntry& entry, R& record) const {
    Decoder d{ByteReader(bytes_.data(), entry.payload + entry.length, entry.payload), {}};
    visit(d, record);
    if (d.problem.empty() && d.in.remaining() != 0)
      d.problem = std::to_string(d.in.remaining()) + " payload bytes left over";
    if (d.problem.empty()) return Status::ok();
    return Status::error(where(entry) + ": " + d.problem);
  }
  // "log.bin: record 12 (depth_read) at byte 3456, tick 7"
  std::string where(const LogEntry& entry) const;

 private:
  struct Decoder {
    static constexpr bool kSchema = false;
    ByteReader in;
    std::string problem;
    bool need(bool ok, const char* name) {
      if (!ok && problem.empty()) problem = std::string("field ") + name + " cut short";
      return ok && problem.empty();
    }
    void u8(const char* n, std::uint8_t& v) { need(in.u8(v), n); }
    void u32(const char* n, std::uint32_t& v) { need(in.u32(v), n); }
    void i32(const char* n, std::int32_t& v) { need(in.i32(v), n); }
    void u64(const char* n, std::uint64_t& v) { need(in.u64(v), n); }
    void i64(const char* n, std::int64_t& v) { need(in.i64(v), n); }
    void f64(const char* n, double& v) { need(in.f64(v), n); }
    bool count(const char* n, std::uint32_t& c, std::size_t element_bytes) {
      if (!need(in.u32(c), n)) return false;
      return need(static_cast<std::size_t>(c) <= in.remaining() / element_bytes, n);
    }
    void text(const char* n, std::string& s) {
      std::uint32_t c = 0;
      if (!count(n, c, 1)) return;
      s.assign(c, '\0');
      need(in.bytes(s.data(), c), n);
    }
    void points(const char* n, std::vector<Point2>& p) {
      std::uint32_t c = 0;
      if (!count(n, c, 16)) return;
      p.resize(c);
      for (Point2& q : p) {
        f64(n, q.x);
        f64(n, q.y);
      }
    }
    bool sized(const char* n, std::uint32_t c, std::size_t expected, std::size_t storage) {
      if (problem.empty() && (c != expected || expected != storage))
        problem = std::string(n) + ": " + std::to_string(c) + " values where the frame holds " +
                  std::to_string(storage);
      return problem.empty();
    }
    void floats(const char* n, std::vector<float>& values, std::size_t expected) {
      std::uint32_t c = 0;
      if (!count(n, c, 4) || !sized(n, c, expected, values.size())) return;
      for (float& f : values) need(in.f32(f), n);
    }
    void bytes(const char* n, std::vector<std::uint8_t>& values, std::size_t expected) {
      std::uint32_t c = 0;
      if (!count(n, c, 1) || !sized(n, c, expected, values.size())) return;
      need(in.bytes(values.data(), c), n);
    }
    void imu_samples(const char* n, hal::ImuSample* samples, std::uint32_t& c,
                     std::size_t capacity) {
      if (!count(n, c, 1)) return;
      if (c > capacity) {
        if (problem.empty())
          problem = std::string(n) + ": " + std::to_string(c) + " samples, room for " +
                    std::to_string(capacity);
        return;
      }
      for (std::uint32_t i = 0; i < c && problem.empty(); ++i) visit_imu_sample(*this, samples[i]);
    }
  };

  std::vector<std::uint8_t> bytes_;
  std::string name_;
  LogMetadata metadata_;
  std::vector<LogEntry> entries_;
  std::vector<std::size_t> tick_ends_;
  bool truncated_ = false;
  std::size_t truncated_at_ = 0;
  std::uint64_t truncated_tick_ = 0;
  std::uint64_t dropped_at_tick_ = 0;
  std::uint64_t dropped_records_ = 0;
  std::uint64_t unknown_records_ = 0;
  std::uint64_t schema_ = 0;
};

}  // namespace sae::replay
