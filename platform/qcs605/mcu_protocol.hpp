#pragma once
// The framed protocol between the host and the motor MCU (documented for the MCU side in
// platform/qcs605/README.md, "Motor MCU protocol"):
//
//   0xA5 0x5A | type (1) | length (1) | payload (length) | CRC-16 (2, little-endian)
//
// The CRC is CRC-16/CCITT-FALSE (polynomial 0x1021, initial value 0xFFFF, no reflection, no final
// XOR; check value 0x29B1 for "123456789") over type, length and payload. All multi-byte fields
// are little-endian. A receiver that meets a bad CRC or an impossible length drops the first
// sync byte and searches for the next 0xA5 0x5A, so it resynchronises after garbage or a lost
// byte without losing the frames that follow.
#include <cstddef>
#include <cstdint>

namespace sae::qcs605::mcu {

constexpr std::uint8_t kSync0 = 0xA5;
constexpr std::uint8_t kSync1 = 0x5A;
constexpr std::size_t kHeaderBytes = 4;  // sync, sync, type, length
constexpr std::size_t kCrcBytes = 2;
constexpr std::size_t kMaxPayloadBytes = 32;
constexpr std::size_t kMaxFrameBytes = kHeaderBytes + kMaxPayloadBytes + kCrcBytes;

enum MessageType : std::uint8_t {
  // host -> MCU
  kVelocityCommand = 0x01,  // VelocityCommandMessage, 8 bytes
  // MCU -> host
  kOdometry = 0x81,  // OdometryMessage, 12 bytes
  kStatus = 0x82,    // StatusMessage (heartbeat, bumper, watchdog), 8 bytes
};

std::uint16_t crc16_ccitt_false(const std::uint8_t* data, std::size_t bytes,
                                std::uint16_t crc = 0xFFFF);

// Velocity in integer units so both sides agree to the bit: mm/s and mrad/s, clamped to int16.
struct VelocityCommandMessage {
  std::uint16_t sequence = 0;  // increments by one per command; the MCU ignores older ones
  std::int16_t linear_mm_s = 0;
  std::int16_t angular_mrad_s = 0;
  std::uint16_t time_to_live_ms = 0;  // the MCU stops the wheels this long after receiving it
                                      // unless a newer command arrives
};
constexpr std::size_t kVelocityCommandBytes = 8;

struct OdometryMessage {
  std::uint32_t mcu_time_us = 0;  // MCU clock, wraps
  std::int32_t left_ticks = 0;    // cumulative encoder counts since MCU start, wraps
  std::int32_t right_ticks = 0;
};
constexpr std::size_t kOdometryBytes = 12;

enum StatusFlags : std::uint8_t {
  kBumperPressed = 1u << 0,
  kWatchdogStopped = 1u << 1,  // the last command's time to live ran out; wheels stopped
  kMotorFault = 1u << 2,
};
struct StatusMessage {
  std::uint32_t uptime_ms = 0;
  std::uint8_t flags = 0;
  std::uint8_t reserved = 0;
  std::uint16_t last_sequence = 0;  // sequence of the command being executed
};
constexpr std::size_t kStatusBytes = 8;

// Writes one frame into `out` (at least kMaxFrameBytes); returns its size, 0 if the payload is
// too long.
std::size_t encode_frame(std::uint8_t type, const std::uint8_t* payload, std::size_t bytes,
                         std::uint8_t* out);
std::size_t encode_velocity(const VelocityCommandMessage& m, std::uint8_t* out);
std::size_t encode_odometry(const OdometryMessage& m, std::uint8_t* out);
std::size_t encode_status(const StatusMessage& m, std::uint8_t* out);
bool decode_velocity(const std::uint8_t* payload, std::size_t bytes, VelocityCommandMessage& m);
bool decode_odometry(const std::uint8_t* payload, std::size_t bytes, OdometryMessage& m);
bool decode_status(const std::uint8_t* payload, std::size_t bytes, StatusMessage& m);

struct ParserCounters {
  std::uint64_t frames = 0;
  std::uint64_t crc_errors = 0;
  std::uint64_t length_errors = 0;
  std::uint64_t discarded_bytes = 0;  // bytes skipped while searching for a frame start
};

// Incremental frame parser over a fixed buffer: feed bytes as they arrive (in any split), take
// whole frames out with next().
class FrameParser {
 public:
  struct Frame {
    std::uint8_t type = 0;
    std::uint8_t length = 0;
    const std::uint8_t* payload = nullptr;  // valid until the next feed()/next()
  };
  // Appends up to `bytes`; returns how many were taken (less when the buffer is full: call
  // next() until false, then feed the rest).
  std::size_t feed(const std::uint8_t* data, std::size_t bytes);
  bool next(Frame& frame);
  const ParserCounters& counters() const { return counters_; }

 private:
  void discard(std::size_t bytes);
  std::uint8_t buffer_[4 * kMaxFrameBytes] = {};
  std::size_t size_ = 0;
  std::size_t consumed_ = 0;  // bytes of the frame last returned, dropped on the next call
  ParserCounters counters_;
};

}  // namespace sae::qcs605::mcu
