// The serial link to the motor MCU over a real pty pair (posix_openpt): the host's driver on the
// slave side, a fake MCU written from the protocol description in platform/qcs605/README.md on
// the master side. Split reads, garbage, CRC errors, the command time to live, silence.
#include <fcntl.h>
#include <stdlib.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstring>
#include <string>
#include <vector>

#include "platform/qcs605/base_drive.hpp"
#include "platform/qcs605/mcu_protocol.hpp"
#include "tests/qcs605/board_devices.hpp"
#include "tests/qcs605/fake_kernel.hpp"

using namespace sae;
namespace mcu = sae::qcs605::mcu;

TEST_CASE("CRC-16/CCITT-FALSE gives the standard's check value for \"123456789\"") {
  // The catalogue of CRC parameters (Williams / reveng) lists check = 0x29B1 for
  // poly 0x1021, init 0xFFFF, refin = refout = false, xorout 0.
  const char* check = "123456789";
  CHECK(mcu::crc16_ccitt_false(reinterpret_cast<const std::uint8_t*>(check), 9) == 0x29B1);
  // Empty input leaves the initial value.
  CHECK(mcu::crc16_ccitt_false(nullptr, 0) == 0xFFFF);
}

TEST_CASE("a velocity command frame is laid out byte for byte as documented") {
  mcu::VelocityCommandMessage m;
  m.sequence = 0x0102;
  m.linear_mm_s = 250;      // 0x00FA
  m.angular_mrad_s = -500;  // 0xFE0C
  m.time_to_live_ms = 300;  // 0x012C
  std::uint8_t frame[mcu::kMaxFrameBytes];
  REQUIRE(mcu::encode_velocity(m, frame) == 14);
  const std::uint8_t expected_head[] = {0xA5, 0x5A, 0x01, 0x08, 0x02, 0x01,
                                        0xFA, 0x00, 0x0C, 0xFE, 0x2C, 0x01};
  CHECK(std::memcmp(frame, expected_head, sizeof expected_head) == 0);
  const std::uint16_t crc = mcu::crc16_ccitt_false(frame + 2, 10);
  CHECK(frame[12] == (crc & 0xFF));
  CHECK(frame[13] == (crc >> 8));
  mcu::FrameParser parser;
  parser.feed(frame, 14);
  mcu::FrameParser::Frame f;
  REQUIRE(parser.next(f));
  mcu::VelocityCommandMessage back;
  REQUIRE(mcu::decode_velocity(f.payload, f.length, back));
  CHECK(back.sequence == 0x0102);
  CHECK(back.linear_mm_s == 250);
  CHECK(back.angular_mrad_s == -500);
  CHECK(back.time_to_live_ms == 300);
}

TEST_CASE("the parser resynchronises after garbage, false sync bytes and a corrupted frame") {
  std::uint8_t good[mcu::kMaxFrameBytes];
  mcu::StatusMessage status;
  status.uptime_ms = 77;
  status.flags = mcu::kBumperPressed;
  const std::size_t n = mcu::encode_status(status, good);
  std::vector<std::uint8_t> stream = {0x00, 0xA5, 0x13, 0xA5, 0x5A, 0x82, 0x08, 0x01};  // junk
  std::vector<std::uint8_t> corrupted(good, good + n);
  corrupted[6] ^= 0x40;  // one payload bit flipped: the CRC no longer matches
  stream.insert(stream.end(), corrupted.begin(), corrupted.end());
  stream.insert(stream.end(), good, good + n);
  stream.insert(stream.end(), {0xA5, 0x5A, 0x82, 200});  // impossible length
  stream.insert(stream.end(), good, good + n);

  mcu::FrameParser parser;
  int frames = 0;
  // One byte at a time: every split of every frame.
  for (const std::uint8_t byte : stream) {
    REQUIRE(parser.feed(&byte, 1) == 1);
    mcu::FrameParser::Frame f;
    while (parser.next(f)) {
      mcu::StatusMessage m;
      REQUIRE(mcu::decode_status(f.payload, f.length, m));
      CHECK(m.uptime_ms == 77);
      ++frames;
    }
  }
  CHECK(frames == 2);
  CHECK(parser.counters().crc_errors >= 1);
  CHECK(parser.counters().length_errors == 1);
}

namespace {

using test::FakeMcu;
using test::ManualClock;

constexpr hal::TimeNs kMs = 1'000'000;

// A pty whose master side the test's fake MCU holds.
struct PtyPair : test::PseudoTerminal {
  PtyPair() { REQUIRE(is_open()); }
};

qcs605::SerialBaseOptions base_options(const std::string& device) {
  qcs605::SerialBaseOptions o;
  o.device = device;
  o.baud = 115200;
  o.left_wheel_m_per_tick = 0.0001;
  o.right_wheel_m_per_tick = 0.0002;
  o.command_time_to_live_s = 0.3;
  o.silence_timeout_s = 0.25;
  o.limits = test::test_base_limits();
  return o;
}

// The host's driver on the slave side of a pty, the fake MCU on the master side.
struct Line {
  PtyPair pty;
  test::FakeKernel kernel;
  ManualClock clock{1'000'000'000};
  FakeMcu mcu_side{pty.master};
};

// The same with the driver open on the line.
struct OpenLine : Line {
  qcs605::SerialBaseDrive drive{kernel, clock};
  OpenLine() { REQUIRE(drive.open(base_options(pty.slave))); }
};

}  // namespace

TEST_CASE_METHOD(Line,
                 "commands reach the MCU clamped, numbered, with their time to live; exit sends "
                 "zero") {
  {
    qcs605::SerialBaseDrive drive(kernel, clock);
    REQUIRE(drive.open(base_options(pty.slave)));
    drive.command({0.25, -0.5});
    drive.command({3.0, 9.0});           // beyond the limits: 0.5 m/s, 2 rad/s
    drive.command({std::nan(""), 1.0});  // not finite: linear 0
    mcu_side.receive(clock.now);
    REQUIRE(mcu_side.executed_commands.size() == 3);
    CHECK(mcu_side.executed_commands[0].sequence == 1);
    CHECK(mcu_side.executed_commands[0].linear_mm_s == 250);
    CHECK(mcu_side.executed_commands[0].angular_mrad_s == -500);
    CHECK(mcu_side.executed_commands[0].time_to_live_ms == 300);
    CHECK(mcu_side.executed_commands[1].sequence == 2);
    CHECK(mcu_side.executed_commands[1].linear_mm_s == 500);
    CHECK(mcu_side.executed_commands[1].angular_mrad_s == 2000);
    CHECK(mcu_side.executed_commands[2].linear_mm_s == 0);
    CHECK(mcu_side.executed_commands[2].angular_mrad_s == 1000);
  }
  // The drive's destructor stopped the base: a zero command that stops at once.
  mcu_side.receive(clock.now);
  REQUIRE(mcu_side.executed_commands.size() == 4);
  CHECK(mcu_side.executed_commands[3].sequence == 4);
  CHECK(mcu_side.executed_commands[3].linear_mm_s == 0);
  CHECK(mcu_side.executed_commands[3].angular_mrad_s == 0);
  CHECK(mcu_side.executed_commands[3].time_to_live_ms == 0);
}

TEST_CASE_METHOD(OpenLine,
                 "a host that stops commanding lets the MCU's time to live stop the wheels") {
  drive.command({0.3, 0.0});
  mcu_side.receive(clock.now);
  const hal::TimeNs sent = clock.now;
  CHECK(mcu_side.linear_mm_s(sent + 299 * kMs) == 300);
  CHECK(mcu_side.linear_mm_s(sent + 301 * kMs) == 0);
  // The MCU reports the stop; the host counts it.
  REQUIRE(mcu_side.send_status(mcu::kWatchdogStopped));
  drive.poll();
  CHECK(drive.counters().watchdog_stops == 1);
}

TEST_CASE_METHOD(OpenLine,
                 "odometry in split reads and among garbage and CRC errors becomes wheel metres") {
  hal::WheelOdometry odometry;
  // Nothing heard yet: the link is not proven, so odometry is a fault.
  CHECK(drive.read_odometry(odometry) == hal::ReadResult::fault);

  REQUIRE(mcu_side.send_odometry(0, 0x7FFFFFF0, -100));  // the first counts are the origin
  CHECK(drive.read_odometry(odometry) == hal::ReadResult::new_data);
  CHECK(odometry.left_wheel_m == 0.0);
  CHECK(odometry.right_wheel_m == 0.0);
  const hal::TimeNs first_read_ns = clock.now;
  CHECK(drive.read_odometry(odometry) == hal::ReadResult::no_new_data);

  // Left wraps: 0x7FFFFFF0 -> 0x80000010 is +32 counts = 0.0032 m; right -100 -> 900 is
  // +1000 counts = 0.2 m. Sent one byte per read, after garbage and a corrupted copy.
  std::uint8_t frame[mcu::kMaxFrameBytes];
  const std::size_t n =
      mcu::encode_odometry({5, static_cast<std::int32_t>(0x80000010u), 900}, frame);
  std::vector<std::uint8_t> stream = {0x5A, 0xA5, 0xA5, 0x00, 0xFF};
  std::vector<std::uint8_t> corrupted(frame, frame + n);
  corrupted[n - 1] ^= 0x01;
  stream.insert(stream.end(), corrupted.begin(), corrupted.end());
  stream.insert(stream.end(), frame, frame + n);
  int new_data = 0;
  for (const std::uint8_t byte : stream) {
    REQUIRE(mcu_side.send(&byte, 1));
    clock.now += kMs;
    const hal::ReadResult r = drive.read_odometry(odometry);
    REQUIRE(r != hal::ReadResult::fault);
    new_data += r == hal::ReadResult::new_data ? 1 : 0;
  }
  CHECK(new_data == 1);
  CHECK(odometry.left_wheel_m == Approx(0.0032));
  CHECK(odometry.right_wheel_m == Approx(0.2));
  // The MCU's stamp on the host's clock (mcu_clock.hpp): the first message (MCU time 0) anchored
  // at its read time less its 18 bytes on the line at 115200 baud (1.5625 ms); the second, MCU
  // time 5 us, read 41 ms later (41 bytes, one a ms), so the offset may rise by the skew bound,
  // 500 ppm of 41 ms = 20.5 us: 5 us + 20.5 us after the anchor.
  CHECK(odometry.stamp_ns == first_read_ns - 1'562'500 + 5'000 + 20'500);
  CHECK(drive.link_counters().crc_errors >= 1);
  CHECK(drive.link_counters().discarded_bytes >= 5);
  CHECK(drive.counters().odometry_messages == 2);
}

TEST_CASE_METHOD(OpenLine,
                 "bumper from the status message, and a silent MCU is a fault until heard again") {
  hal::WheelOdometry odometry;
  REQUIRE(mcu_side.send_status(mcu::kBumperPressed));
  CHECK(drive.read_odometry(odometry) == hal::ReadResult::no_new_data);
  CHECK(drive.bumper().pressed);
  REQUIRE(mcu_side.send_status(0));
  drive.poll();
  CHECK_FALSE(drive.bumper().pressed);

  clock.now += 250 * kMs;  // exactly the timeout: still heard
  CHECK(drive.read_odometry(odometry) == hal::ReadResult::no_new_data);
  clock.now += 1 * kMs;
  CHECK(drive.read_odometry(odometry) == hal::ReadResult::fault);
  CHECK(drive.read_odometry(odometry) == hal::ReadResult::fault);
  CHECK(drive.counters().silences == 1);
  REQUIRE(mcu_side.send_status(0));
  CHECK(drive.read_odometry(odometry) == hal::ReadResult::no_new_data);
  // A motor fault reported by the MCU is a fault of the odometry too.
  REQUIRE(mcu_side.send_status(mcu::kMotorFault));
  CHECK(drive.read_odometry(odometry) == hal::ReadResult::fault);
}

TEST_CASE("a serial device that is missing or not a tty is refused by name") {
  test::FakeKernel kernel;
  ManualClock clock(1'000'000'000);
  qcs605::SerialBaseDrive drive(kernel, clock);
  Status s = drive.open(base_options("/nonexistent/ttyHS1"));
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("/nonexistent/ttyHS1: cannot open: ENOENT"));
  s = drive.open(base_options("/dev/null"));
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("/dev/null: not a serial line"));
  qcs605::SerialBaseOptions o = base_options("/dev/null");
  o.baud = 12345;
  s = drive.open(o);
  REQUIRE_FALSE(s);
  CHECK_THAT(s.message(), Catch::Contains("base.baud = 12345"));
}
