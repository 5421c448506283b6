#include "platform/replay/log_reader.hpp"

#include <cinttypes>
#include <cstdio>

#include "platform/replay/crc32c.hpp"

namespace sae::replay {

namespace {

std::string hex(std::uint64_t v, int digits) {
  char text[32];
  std::snprintf(text, sizeof text, "0x%0*" PRIx64, digits, v);
  return text;
}

std::uint32_t read_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

}  // namespace

std::string LogReader::where(const LogEntry& entry) const {
  return name_ + ": record " + std::to_string(entry.index) + " (" + record_type_name(entry.type) +
         ") at byte " + std::to_string(entry.offset) +
         (entry.tick == 0 ? std::string(", before the first tick")
                          : ", tick " + std::to_string(entry.tick));
}

Status LogReader::open(std::vector<std::uint8_t> bytes, const std::string& name) {
  *this = LogReader();
  bytes_ = std::move(bytes);
  name_ = name;
  const std::uint8_t* data = bytes_.data();
  const std::size_t size = bytes_.size();
  if (size < 8 || std::memcmp(data, kLogMagic, 8) != 0)
    return Status::error(name + ": not a sae replay log (no SAELOG header at byte 0)");
  if (size < kLogHeaderBytes)
    return Status::error(name + ": the log header is cut short (" + std::to_string(size) + " of " +
                         std::to_string(kLogHeaderBytes) + " bytes)");
  const std::uint32_t version = read_u32(data + 8);
  if (version != kLogVersion)
    return Status::error(name + ": log format version " + std::to_string(version) +
                         " at byte 8; this build reads version " + std::to_string(kLogVersion));
  schema_ = static_cast<std::uint64_t>(read_u32(data + 12)) |
            (static_cast<std::uint64_t>(read_u32(data + 16)) << 32);
  if (schema_ != schema_hash())
    return Status::error(name + ": log schema " + hex(schema_, 16) +
                         " at byte 12 differs from this build's " + hex(schema_hash(), 16) +
                         " (record layouts changed since it was recorded; record it again)");

  bool seen[6] = {false, false, false, false, false, false};
  bool indexing = true;
  std::uint64_t tick = 1;
  std::size_t offset = kLogHeaderBytes;
  for (std::size_t index = 0; offset < size; ++index) {
    LogEntry e;
    e.offset = offset;
    e.index = index;
    e.tick = tick;
    if (size - offset < kRecordHeaderBytes) {
      truncated_ = true;
      truncated_at_ = offset;
      break;
    }
    e.type = static_cast<std::uint16_t>(data[offset] | (data[offset + 1] << 8));
    const auto stored_check =
        static_cast<std::uint16_t>(data[offset + 2] | (data[offset + 3] << 8));
    e.length = read_u32(data + offset + 4);
    const std::uint8_t checked[6] = {data[offset],     data[offset + 1], data[offset + 4],
                                     data[offset + 5], data[offset + 6], data[offset + 7]};
    const auto check = static_cast<std::uint16_t>(crc32c(checked, 6));
    const bool is_metadata = e.type >= 1 && e.type <= 5;
    if (is_metadata && entries_.empty()) e.tick = 0;
    if (check != stored_check || e.length > kMaxPayloadBytes)
      return Status::error(name + ": record " + std::to_string(index) + " at byte " +
                           std::to_string(offset) + ", tick " + std::to_string(tick) +
                           ": corrupted record header (type " + hex(e.type, 4) + ", length " +
                           std::to_string(e.length) + ", header check " + hex(stored_check, 4) +
                           " where the header gives " + hex(check, 4) + ")");
    e.payload = offset + kRecordHeaderBytes;
    if (size - e.payload < static_cast<std::size_t>(e.length) + kRecordTrailerBytes) {
      truncated_ = true;
      truncated_at_ = offset;
      break;
    }
    const std::uint32_t stored_crc = read_u32(data + e.payload + e.length);
    const std::uint32_t crc = crc32c(data + offset, kRecordHeaderBytes + e.length);
    if (stored_crc != crc)
      return Status::error(where(e) + ": CRC-32C " + hex(stored_crc, 8) + " stored, " +
                           hex(crc, 8) + " computed: the record is corrupted");
    offset = e.payload + e.length + kRecordTrailerBytes;
    if (!is_known_record_type(e.type)) {
      ++unknown_records_;
      continue;
    }
    Status s = Status::ok();
    if (is_metadata) {
      for_each_record(metadata_, [&](auto& record) {
        if (static_cast<std::uint16_t>(type_of(record)) == e.type) s = decode(e, record);
      });
    } else if (e.type == static_cast<std::uint16_t>(RecordType::dropped)) {
      DroppedRecord d;
      s = decode(e, d);
      dropped_records_ += d.records;
      if (dropped_at_tick_ == 0) dropped_at_tick_ = tick;
      indexing = false;
    } else {
      for (int m = 1; m <= 5; ++m)
        if (!seen[m])
          return Status::error(where(e) + ": a tick record before the " +
                               record_type_name(static_cast<std::uint16_t>(m)) + " record");
      if (indexing) {
        entries_.push_back(e);
        if (e.type == static_cast<std::uint16_t>(RecordType::tick_end)) {
          tick_ends_.push_back(entries_.size() - 1);
          ++tick;
        }
      }
    }
    if (!s) return s;
    if (is_metadata) seen[e.type] = true;
  }
  for (int m = 1; m <= 5; ++m)
    if (!seen[m]) {
      if (truncated_)
        return Status::error(name + ": cut off at byte " + std::to_string(truncated_at_) +
                             " before its " + record_type_name(static_cast<std::uint16_t>(m)) +
                             " record");
      return Status::error(name + ": the log has no " +
                           record_type_name(static_cast<std::uint16_t>(m)) + " record");
    }
  if (truncated_) truncated_tick_ = tick;
  if (!complete()) {
    // What follows the last complete tick belongs to a tick the log does not hold whole.
    const std::size_t keep = tick_ends_.empty() ? 0 : tick_ends_.back() + 1;
    entries_.resize(keep);
  }
  return Status::ok();
}

}  // namespace sae::replay
