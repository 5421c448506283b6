#include "platform/qcs605/mcu_protocol.hpp"

#include <cstring>

namespace sae::qcs605::mcu {

namespace {
void put16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xff);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xff);
}
std::uint16_t get16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (static_cast<unsigned>(p[1]) << 8));
}
std::uint32_t get32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}
}  // namespace

std::uint16_t crc16_ccitt_false(const std::uint8_t* data, std::size_t bytes, std::uint16_t crc) {
  for (std::size_t i = 0; i < bytes; ++i) {
    crc = static_cast<std::uint16_t>(crc ^ (static_cast<unsigned>(data[i]) << 8));
    for (int bit = 0; bit < 8; ++bit)
      crc = (crc & 0x8000u) ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021u)
                            : static_cast<std::uint16_t>(crc << 1);
  }
  return crc;
}

std::size_t encode_frame(std::uint8_t type, const std::uint8_t* payload, std::size_t bytes,
                         std::uint8_t* out) {
  if (bytes > kMaxPayloadBytes) return 0;
  out[0] = kSync0;
  out[1] = kSync1;
  out[2] = type;
  out[3] = static_cast<std::uint8_t>(bytes);
  if (bytes > 0) std::memcpy(out + kHeaderBytes, payload, bytes);
  put16(out + kHeaderBytes + bytes, crc16_ccitt_false(out + 2, 2 + bytes));
  return kHeaderBytes + bytes + kCrcBytes;
}

std::size_t encode_velocity(const VelocityCommandMessage& m, std::uint8_t* out) {
  std::uint8_t p[kVelocityCommandBytes];
  put16(p, m.sequence);
  put16(p + 2, static_cast<std::uint16_t>(m.linear_mm_s));
  put16(p + 4, static_cast<std::uint16_t>(m.angular_mrad_s));
  put16(p + 6, m.time_to_live_ms);
  return encode_frame(kVelocityCommand, p, sizeof p, out);
}
std::size_t encode_odometry(const OdometryMessage& m, std::uint8_t* out) {
  std::uint8_t p[kOdometryBytes];
  put32(p, m.mcu_time_us);
  put32(p + 4, static_cast<std::uint32_t>(m.left_ticks));
  put32(p + 8, static_cast<std::uint32_t>(m.right_ticks));
  return encode_frame(kOdometry, p, sizeof p, out);
}
std::size_t encode_status(const StatusMessage& m, std::uint8_t* out) {
  std::uint8_t p[kStatusBytes];
  put32(p, m.uptime_ms);
  p[4] = m.flags;
  p[5] = m.reserved;
  put16(p + 6, m.last_sequence);
  return encode_frame(kStatus, p, sizeof p, out);
}

bool decode_velocity(const std::uint8_t* p, std::size_t bytes, VelocityCommandMessage& m) {
  if (bytes != kVelocityCommandBytes) return false;
  m.sequence = get16(p);
  m.linear_mm_s = static_cast<std::int16_t>(get16(p + 2));
  m.angular_mrad_s = static_cast<std::int16_t>(get16(p + 4));
  m.time_to_live_ms = get16(p + 6);
  return true;
}
bool decode_odometry(const std::uint8_t* p, std::size_t bytes, OdometryMessage& m) {
  if (bytes != kOdometryBytes) return false;
  m.mcu_time_us = get32(p);
  m.left_ticks = static_cast<std::int32_t>(get32(p + 4));
  m.right_ticks = static_cast<std::int32_t>(get32(p + 8));
  return true;
}
bool decode_status(const std::uint8_t* p, std::size_t bytes, StatusMessage& m) {
  if (bytes != kStatusBytes) return false;
  m.uptime_ms = get32(p);
  m.flags = p[4];
  m.reserved = p[5];
  m.last_sequence = get16(p + 6);
  return true;
}

std::size_t FrameParser::feed(const std::uint8_t* data, std::size_t bytes) {
  discard(consumed_);
  consumed_ = 0;
  const std::size_t room = sizeof buffer_ - size_;
  const std::size_t taken = bytes < room ? bytes : room;
  std::memcpy(buffer_ + size_, data, taken);
  size_ += taken;
  return taken;
}

void FrameParser::discard(std::size_t bytes) {
  std::memmove(buffer_, buffer_ + bytes, size_ - bytes);
  size_ -= bytes;
}

bool FrameParser::next(Frame& frame) {
  discard(consumed_);
  consumed_ = 0;
  for (;;) {
    // Search for the sync pair; a lone 0xA5 at the very end may be the start of one.
    std::size_t start = 0;
    while (start < size_ &&
           !(buffer_[start] == kSync0 && (start + 1 == size_ || buffer_[start + 1] == kSync1)))
      ++start;
    if (start > 0) {
      counters_.discarded_bytes += start;
      discard(start);
    }
    if (size_ < kHeaderBytes) return false;
    const std::size_t length = buffer_[3];
    if (length > kMaxPayloadBytes) {
      ++counters_.length_errors;
      ++counters_.discarded_bytes;
      discard(1);
      continue;
    }
    const std::size_t total = kHeaderBytes + length + kCrcBytes;
    if (size_ < total) return false;
    const std::uint16_t crc = crc16_ccitt_false(buffer_ + 2, 2 + length);
    if (crc != get16(buffer_ + kHeaderBytes + length)) {
      // Perhaps this was no frame start at all (a sync pair inside garbage or inside a frame
      // whose start was lost): step past this sync byte and search again.
      ++counters_.crc_errors;
      ++counters_.discarded_bytes;
      discard(1);
      continue;
    }
    frame.type = buffer_[2];
    frame.length = static_cast<std::uint8_t>(length);
    frame.payload = buffer_ + kHeaderBytes;
    consumed_ = total;
    ++counters_.frames;
    return true;
  }
}

}  // namespace sae::qcs605::mcu
