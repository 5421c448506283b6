#pragma once
// The devices of a fake QCS605 board as the kernel shows them, for the QCS605 tests: an IIO IMU
// as a sysfs tree with its FIFO, the IIO scan layout, the motor MCU's pty and the MCU's side of
// the serial protocol (platform/qcs605/README.md). simulated_board.hpp drives these from the
// simulator; the driver tests drive them by hand. Nothing here needs the simulator, so the
// engine-side (cross) build compiles the tests that use it.
#include <fcntl.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "hal/hal.hpp"
#include "platform/qcs605/mcu_protocol.hpp"
#include "tests/qcs605/fake_kernel.hpp"

namespace sae::test {

// One IIO device in a sysfs tree in `folder`: its attributes and scan elements under
// sys/bus/iio/devices/<node>, and the FIFO dev/<node> that stands for its character device.
class FakeIioDevice {
 public:
  FakeIioDevice(const TemporaryFolder& folder, std::string node)
      : folder_(folder), node_(std::move(node)), dir_("sys/bus/iio/devices/" + node_) {}

  // Writes `value` and a newline to the attribute file <node>/<name>.
  void attribute(const std::string& name, const std::string& value) const {
    folder_.write(dir_ + "/" + name, value + "\n");
  }
  // The three files of scan element in_<channel>: enabled or not, its index and its type.
  void element(const std::string& channel, int index, const std::string& type, bool enabled) const {
    const std::string e = dir_ + "/scan_elements/in_" + channel;
    folder_.write(e + "_en", enabled ? "1\n" : "0\n");
    folder_.write(e + "_index", std::to_string(index) + "\n");
    folder_.write(e + "_type", type + "\n");
  }
  // Makes dev/ and the FIFO in it; false if the FIFO could not be made.
  bool make_fifo() const {
    ::mkdir(dev_dir().c_str(), 0755);
    return ::mkfifo(fifo_path().c_str(), 0600) == 0;
  }
  std::string dev_dir() const { return folder_.path() + "/dev"; }
  std::string fifo_path() const { return dev_dir() + "/" + node_; }
  const std::string& sysfs_dir() const { return dir_; }  // relative to the folder

 private:
  const TemporaryFolder& folder_;
  std::string node_;
  std::string dir_;
};

// The layout most tests use, as iio:device0 named `name`: gyro x, y, z and accelerometer x, y, z
// as little-endian signed 16-bit at bytes 0-11 of a 24-byte scan, the 64-bit timestamp at 16,
// every element off and the buffer disabled (the driver enables what it reads), the FIFO made.
// False if the FIFO could not be made.
inline bool write_six_axis_imu(const TemporaryFolder& folder, const std::string& name,
                               const std::string& gyro_scale, const std::string& accel_scale) {
  const FakeIioDevice imu(folder, "iio:device0");
  imu.attribute("name", name);
  imu.attribute("buffer/enable", "0");
  imu.attribute("buffer/length", "2");
  imu.attribute("current_timestamp_clock", "realtime");
  imu.attribute("in_anglvel_scale", gyro_scale);
  imu.attribute("in_accel_scale", accel_scale);
  const char* channels[] = {"anglvel_x", "anglvel_y", "anglvel_z", "accel_x", "accel_y", "accel_z"};
  for (int i = 0; i < 6; ++i) imu.element(channels[i], i, "le:s16/16>>0", false);
  imu.element("timestamp", 6, "le:s64/64>>0", false);
  return imu.make_fifo();
}

// One scan of write_six_axis_imu's layout: six counts (gyro x y z, accel x y z) and the stamp.
constexpr std::size_t kSixAxisScanBytes = 24;
inline void encode_six_axis_scan(const std::int16_t counts[6], std::int64_t stamp_ns,
                                 std::uint8_t* scan) {
  for (int axis = 0; axis < 6; ++axis) {
    const auto bits = static_cast<std::uint16_t>(counts[axis]);
    scan[2 * axis] = static_cast<std::uint8_t>(bits & 0xFF);
    scan[2 * axis + 1] = static_cast<std::uint8_t>(bits >> 8);
  }
  for (int b = 12; b < 16; ++b) scan[b] = 0;
  for (int b = 0; b < 8; ++b)
    scan[16 + b] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(stamp_ns) >> (8 * b));
}

// A pseudo-terminal pair: the host's driver opens `slave`, the fake MCU reads and writes
// `master` (non-blocking). is_open() is false when the system gave no pty.
class PseudoTerminal {
 public:
  PseudoTerminal() {
    master = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (master >= 0 && grantpt(master) == 0 && unlockpt(master) == 0) slave = ptsname(master);
  }
  ~PseudoTerminal() {
    if (master >= 0) ::close(master);
  }
  PseudoTerminal(const PseudoTerminal&) = delete;
  PseudoTerminal& operator=(const PseudoTerminal&) = delete;
  bool is_open() const { return master >= 0 && !slave.empty(); }

  int master = -1;
  std::string slave;
};

// The motor MCU's side of the serial line, as platform/qcs605/README.md describes it: every
// velocity command frame whose CRC matched is received; one numbered after the command in force
// (a higher sequence, modulo 2^16) replaces it, and the wheels follow it until its time to live
// runs out.
class FakeMcu {
 public:
  explicit FakeMcu(int master) : master_(master) {}

  // Reads all the host wrote since the last call, at MCU time `now_ns`; calls
  // executed(command) for each command that replaced the one in force.
  template <typename OnExecuted>
  void receive(std::int64_t now_ns, OnExecuted executed) {
    namespace mcu = qcs605::mcu;
    std::uint8_t chunk[256];
    for (;;) {
      const ssize_t got = ::read(master_, chunk, sizeof chunk);
      if (got <= 0) break;  // nothing more, or the host closed its side (EIO)
      std::size_t offset = 0;
      while (offset < static_cast<std::size_t>(got)) {
        offset += parser_.feed(chunk + offset, static_cast<std::size_t>(got) - offset);
        mcu::FrameParser::Frame f;
        while (parser_.next(f)) {
          mcu::VelocityCommandMessage m;
          if (f.type != mcu::kVelocityCommand || !mcu::decode_velocity(f.payload, f.length, m))
            continue;
          received.push_back(m);
          if (has_command_ && static_cast<std::int16_t>(m.sequence - command_.sequence) <= 0)
            continue;  // older or repeated
          command_ = m;
          has_command_ = true;
          received_at_ns_ = now_ns;
          executed_commands.push_back(m);
          executed(m);
        }
      }
    }
  }
  void receive(std::int64_t now_ns) {
    receive(now_ns, [](const qcs605::mcu::VelocityCommandMessage&) {});
  }

  // True once the command in force has outlived its time to live at `now_ns`: the wheels stop.
  bool time_to_live_expired(std::int64_t now_ns) const {
    return has_command_ && now_ns - received_at_ns_ > command_.time_to_live_ms * 1'000'000LL;
  }
  // The linear speed the wheels run at, at `now_ns`.
  std::int16_t linear_mm_s(std::int64_t now_ns) const {
    return has_command_ && !time_to_live_expired(now_ns) ? command_.linear_mm_s : 0;
  }
  const qcs605::mcu::VelocityCommandMessage& command() const { return command_; }

  // Writes `n` bytes to the host; false (and counted) when the line took fewer.
  bool send(const std::uint8_t* bytes, std::size_t n) {
    const bool whole = ::write(master_, bytes, n) == static_cast<ssize_t>(n);
    if (!whole) ++write_failures;
    return whole;
  }
  bool send_odometry(std::uint32_t mcu_time_us, std::int32_t left_ticks, std::int32_t right_ticks) {
    std::uint8_t frame[qcs605::mcu::kMaxFrameBytes];
    return send(frame, qcs605::mcu::encode_odometry({mcu_time_us, left_ticks, right_ticks}, frame));
  }
  // A status frame acknowledging `sequence` (by default the command in force).
  bool send_status(std::uint32_t uptime_ms, std::uint8_t flags, std::uint16_t sequence) {
    std::uint8_t frame[qcs605::mcu::kMaxFrameBytes];
    return send(frame, qcs605::mcu::encode_status({uptime_ms, flags, 0, sequence}, frame));
  }
  bool send_status(std::uint8_t flags) { return send_status(0, flags, command_.sequence); }

  std::vector<qcs605::mcu::VelocityCommandMessage> received;           // every decoded command
  std::vector<qcs605::mcu::VelocityCommandMessage> executed_commands;  // those that took over
  std::uint64_t write_failures = 0;

 private:
  int master_;
  qcs605::mcu::FrameParser parser_;
  qcs605::mcu::VelocityCommandMessage command_;
  bool has_command_ = false;
  std::int64_t received_at_ns_ = 0;
};

// A hal::Clock the test sets by hand; a sleep moves it forward to the deadline.
class ManualClock final : public hal::Clock {
 public:
  explicit ManualClock(hal::TimeNs start_ns = 0) : now(start_ns) {}
  hal::TimeNs now_ns() const override { return now; }
  void sleep_until_ns(hal::TimeNs deadline_ns) override { now = std::max(now, deadline_ns); }
  hal::TimeNs now;
};

// The limits of the base the driver tests run: 0.5 m/s, 2 rad/s, 1 m/s2, 4 rad/s2, a 0.23 m
// wheel base and a 0.17 m footprint radius.
inline hal::BaseLimits test_base_limits() { return {0.5, 2.0, 1.0, 4.0, 0.23, 0.17}; }

}  // namespace sae::test
