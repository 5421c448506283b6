// The MCU's odometry clock mapped onto the host's (platform/qcs605/mcu_clock.hpp), through the
// serial driver over a real pty with a fake MCU: the stamps the HAL returns against the true
// sampling times the test knows. The bound every mapped stamp must meet follows from the model
// (derived in mcu_clock.hpp): with the skew bound r (500 ppm) and the true offset's rate rho,
//   0 <= stamp - true time <= min over earlier samples j of (excess_j + (r - rho) * (t_k - t_j))
// where excess_j is sample j's delay beyond its time on the wire. The tests take the samples of
// the last 2 s only, a weaker bound they compute from the delays they drew:
//   stamp - true time <= (least excess of the last 2 s) + (r - rho) * 2 s,
// plus 1 us for the stamps' microsecond resolution.
#include <fcntl.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "hal/support/random.hpp"
#include "platform/qcs605/base_drive.hpp"
#include "platform/qcs605/mcu_protocol.hpp"
#include "tests/qcs605/board_devices.hpp"
#include "tests/qcs605/fake_kernel.hpp"

using namespace sae;
namespace mcu = sae::qcs605::mcu;

namespace {

constexpr hal::TimeNs kMs = 1'000'000;
constexpr hal::TimeNs kUs = 1'000;
constexpr hal::TimeNs kWireNs = 1'562'500;  // 18 bytes x 10 bits at 115200 baud
constexpr double kSkewBound = 500e-6;       // McuClockOptions::max_skew_ppm's default

using test::ManualClock;

// A pty whose master side the test's fake MCU writes.
struct PtyPair : test::PseudoTerminal {
  PtyPair() { REQUIRE(is_open()); }
};

// The host's driver on the slave side of a pty and the fake MCU's writes on the master side.
struct Link {
  PtyPair pty;
  test::FakeKernel kernel;
  ManualClock clock;
  qcs605::SerialBaseDrive drive{kernel, clock};
  test::FakeMcu mcu{pty.master};

  Link() {
    qcs605::SerialBaseOptions o;
    o.device = pty.slave;
    o.baud = 115200;
    o.left_wheel_m_per_tick = o.right_wheel_m_per_tick = 0.001;
    o.silence_timeout_s = 60.0;  // the tests read at their own pace
    o.limits = test::test_base_limits();
    REQUIRE(drive.open(o));
  }
  void send(std::uint32_t mcu_time_us, std::int32_t ticks) {
    REQUIRE(mcu.send_odometry(mcu_time_us, ticks, ticks));
  }
  // Reads at host time `now_ns`; the odometry the HAL returns, if new.
  bool read(hal::TimeNs now_ns, hal::WheelOdometry& odometry) {
    clock.now = now_ns;
    return drive.read_odometry(odometry) == hal::ReadResult::new_data;
  }
};

// A fake MCU sending odometry at 50 Hz with random transport delays, its clock off the host's by
// an offset that changes at `offset_rate` (rho: -skew of the MCU's clock), read by the host every
// `read_period_ns` (0: as each message arrives). Checks every stamp the HAL returns against the
// bound above; returns the largest error.
struct RunResult {
  hal::TimeNs max_error_ns = 0;
  hal::TimeNs max_naive_error_ns = 0;  // stamping on arrival, as before the mapping
  std::uint64_t returned = 0;
  std::uint64_t bound_violations = 0;
  std::uint64_t early = 0;  // stamps before the true sampling time
  std::vector<hal::TimeNs> stamps;
};

struct Message {
  hal::TimeNs true_ns;     // when the MCU sampled, on the host's clock
  hal::TimeNs arrival_ns;  // when its last byte reached the host
  std::uint32_t mcu_time_us;
};

// Sampling every 20 ms from 10 ms on; MCU time = host time - offset, the offset starting at
// 7.345678912 s and changing at `offset_rate`; the MCU's u32 microsecond counter starts 100 s
// before it wraps, so every run crosses a wrap.
std::vector<Message> fake_mcu_messages(double offset_rate, double duration_s,
                                       hal::TimeNs max_extra_delay_ns, std::uint64_t seed) {
  std::uint64_t rng = seed;
  std::vector<Message> messages;
  hal::TimeNs last_arrival_ns = 0;
  const double origin_ns = (4'294'967'296.0 - 100e6) * 1000.0;
  for (hal::TimeNs t = 10 * kMs; t < hal::from_seconds(duration_s); t += 20 * kMs) {
    const auto extra = static_cast<hal::TimeNs>(sae::splitmix64(rng) %
                                                static_cast<std::uint64_t>(max_extra_delay_ns + 1));
    // A serial line delivers in order: a message never overtakes the one before.
    const hal::TimeNs arrival = std::max(last_arrival_ns, t + kWireNs + extra);
    last_arrival_ns = arrival;
    const double offset_ns = 7'345'678'912.0 + offset_rate * static_cast<double>(t);
    const double mcu_ns = static_cast<double>(t) - offset_ns + origin_ns;
    const auto mcu_us = static_cast<std::int64_t>(std::floor(mcu_ns / 1000.0));
    messages.push_back({t, arrival, static_cast<std::uint32_t>(mcu_us)});
  }
  return messages;
}

// The host reads every `read_period_ns` (0: as each message arrives); before each read the fake
// MCU writes the messages that have arrived by then into the pty. Checks every stamp the HAL
// returns against the bound above.
RunResult run_link(double offset_rate, double duration_s, hal::TimeNs max_extra_delay_ns,
                   hal::TimeNs read_period_ns, std::uint64_t seed) {
  const std::vector<Message> messages =
      fake_mcu_messages(offset_rate, duration_s, max_extra_delay_ns, seed);
  Link link;
  RunResult result;
  std::deque<std::pair<hal::TimeNs, hal::TimeNs>> recent;  // (read time, excess), last 2 s
  std::size_t written = 0;
  std::int32_t ticks = 0;
  hal::TimeNs read_ns = 0;
  while (written < messages.size()) {
    read_ns = read_period_ns > 0 ? read_ns + read_period_ns : messages[written].arrival_ns;
    hal::TimeNs newest_true_ns = -1;
    for (; written < messages.size() && messages[written].arrival_ns <= read_ns; ++written) {
      link.send(messages[written].mcu_time_us, ticks += 3);
      newest_true_ns = messages[written].true_ns;
      recent.emplace_back(read_ns, read_ns - kWireNs - newest_true_ns);
    }
    hal::WheelOdometry odometry;
    if (!link.read(read_ns, odometry)) continue;
    REQUIRE(newest_true_ns >= 0);
    while (read_ns - recent.front().first > 2'000 * kMs) recent.pop_front();
    hal::TimeNs least_excess = recent.front().second;
    for (const auto& r : recent) least_excess = std::min(least_excess, r.second);
    const auto drift_ns = static_cast<hal::TimeNs>((kSkewBound - offset_rate) * 2e9);
    const hal::TimeNs error = odometry.stamp_ns - newest_true_ns;
    ++result.returned;
    result.stamps.push_back(odometry.stamp_ns);
    if (error < -kUs) ++result.early;
    if (newest_true_ns > 2'000 * kMs) {
      if (error > least_excess + drift_ns + kUs) ++result.bound_violations;
      result.max_error_ns = std::max(result.max_error_ns, error);
    }
    result.max_naive_error_ns = std::max(result.max_naive_error_ns, read_ns - newest_true_ns);
  }
  CHECK(link.drive.counters().odometry_messages == messages.size());
  CHECK(link.drive.counters().mcu_reboots == 0);
  CHECK(link.drive.mcu_clock().counters().reanchors == 0);
  return result;
}

}  // namespace

TEST_CASE("a constant offset without extra delay maps every MCU stamp exactly") {
  const RunResult r = run_link(0.0, 30.0, 0, 0, 1);
  CHECK(r.returned == 1500);
  CHECK(r.early == 0);
  CHECK(r.bound_violations == 0);
  // Every sample's delay is its wire time, which the mapping takes off: only the stamps'
  // microsecond resolution is left.
  CHECK(r.max_error_ns <= kUs);
  CHECK(r.max_naive_error_ns == kWireNs);
}

TEST_CASE("random positive delays: the mapped stamps converge on the true sampling times") {
  // Up to 30 ms of extra delay, each message read on arrival.
  const RunResult r = run_link(0.0, 120.0, 30 * kMs, 0, 7);
  CHECK(r.returned > 5000);
  CHECK(r.early == 0);
  CHECK(r.bound_violations == 0);
  // The bound in numbers: 100 samples in 2 s, delays uniform in [0, 30 ms]: the least is under
  // 1 ms unless all 100 are above it ((29/30)^100 = 3 %); plus 500 ppm x 2 s = 1 ms.
  CHECK(r.max_error_ns < 4 * kMs);
  CHECK(r.max_naive_error_ns > 25 * kMs);
}

TEST_CASE("reads once per 100 ms tick, as the engine does: the stamps stay within the bound") {
  const RunResult r = run_link(0.0, 120.0, 5 * kMs, 100 * kMs, 11);
  CHECK(r.returned == 1200);
  CHECK(r.early == 0);
  CHECK(r.bound_violations == 0);
  // The newest message of a tick waited up to 20 ms for the read; stamped on arrival it would be
  // late by up to a whole tick's worth of batching plus the delays.
  CHECK(r.max_error_ns < r.max_naive_error_ns);
}

TEST_CASE("an MCU clock 100 ppm fast or slow is followed within the bound") {
  // Offset rate -100 ppm: the MCU's clock runs fast (the offset falls, the minimum follows it at
  // once); +100 ppm: it runs slow (the estimate rises at up to 500 ppm to follow).
  for (const double rate : {-100e-6, 100e-6}) {
    const RunResult r = run_link(rate, 600.0, 10 * kMs, 0, 3);
    INFO("offset rate " << rate);
    CHECK(r.early == 0);
    CHECK(r.bound_violations == 0);
    CHECK(r.max_error_ns < 4 * kMs);
  }
}

TEST_CASE("the same messages give bit-identical stamps (no wall clock in the mapping)") {
  const RunResult a = run_link(100e-6, 60.0, 10 * kMs, 100 * kMs, 5);
  const RunResult b = run_link(100e-6, 60.0, 10 * kMs, 100 * kMs, 5);
  REQUIRE(a.stamps.size() == 600);
  CHECK(a.stamps == b.stamps);
}

TEST_CASE("an MCU reboot restarts the mapping and the encoder origin; distance stays continuous") {
  Link link;
  hal::WheelOdometry odometry;
  const hal::TimeNs offset_ns = 3'000'000'000;  // host = MCU + 3 s before the reboot
  std::int32_t ticks = 0;
  hal::TimeNs t = 0;
  for (int i = 0; i < 100; ++i) {  // 2 s at 50 Hz, 10 counts (1 cm) a message
    t += 20 * kMs;
    link.send(static_cast<std::uint32_t>((t - offset_ns + 5'000'000'000) / kUs), ticks += 10);
    REQUIRE(link.read(t + kWireNs, odometry));
    CHECK(odometry.stamp_ns == t);
  }
  CHECK(odometry.left_wheel_m == Approx(0.99));  // 99 steps after the origin
  // The MCU reboots: its clock and its counters restart from 0 and it is heard 300 ms later.
  hal::TimeNs boot_ns = t + 300 * kMs;
  ticks = 0;
  for (int i = 0; i < 50; ++i) {
    t = boot_ns + i * 20 * kMs;
    link.send(static_cast<std::uint32_t>((t - boot_ns) / kUs), ticks += 10);
    REQUIRE(link.read(t + kWireNs, odometry));
    CHECK(odometry.stamp_ns == t);
  }
  CHECK(link.drive.counters().mcu_reboots == 1);
  CHECK(link.drive.mcu_clock().counters().reboots == 1);
  // The first message after the reboot is the new origin: 49 more steps of 1 cm.
  CHECK(odometry.left_wheel_m == Approx(0.99 + 0.49));
}

TEST_CASE("out-of-order messages are dropped; a late one is stamped by the MCU's clock") {
  Link link;
  hal::WheelOdometry odometry;
  const hal::TimeNs offset_ns = 1'000'000'000;
  const auto mcu_us = [&](hal::TimeNs host_ns) {
    return static_cast<std::uint32_t>((host_ns - offset_ns) / kUs);
  };
  hal::TimeNs t = 2'000 * kMs;
  for (int i = 0; i < 50; ++i, t += 20 * kMs) {
    link.send(mcu_us(t), 10 * i);
    REQUIRE(link.read(t + kWireNs, odometry));
  }
  const double metres = odometry.left_wheel_m;
  // A message stamped 30 ms before the newest one (and with fewer counts): out of order.
  link.send(mcu_us(t - 50 * kMs), 10);
  CHECK_FALSE(link.read(t + kWireNs, odometry));
  CHECK(link.drive.counters().odometry_out_of_order == 1);
  CHECK(link.drive.mcu_clock().counters().out_of_order == 1);
  CHECK(odometry.left_wheel_m == metres);
  // A message delayed by 200 ms: stamped when the MCU sampled it, not when it came.
  const hal::TimeNs offset_before = link.drive.mcu_clock().offset_ns();
  link.send(mcu_us(t), 500);
  REQUIRE(link.read(t + 200 * kMs + kWireNs, odometry));
  // The offset estimate may rise by the skew bound only: 500 ppm of 220 ms = 110 us.
  CHECK(link.drive.mcu_clock().offset_ns() - offset_before == 110 * kUs);
  CHECK(odometry.stamp_ns == t + 110 * kUs);
  // A prompt message brings the estimate back to the true offset.
  t += 220 * kMs;
  link.send(mcu_us(t), 510);
  REQUIRE(link.read(t + kWireNs, odometry));
  CHECK(odometry.stamp_ns == t);
  CHECK(link.drive.mcu_clock().counters().reanchors == 0);
}

TEST_CASE("an MCU clock that slows past the skew bound is re-anchored") {
  Link link;
  hal::WheelOdometry odometry;
  // The MCU's clock stops advancing (a frozen timer): every sample lands higher above the
  // estimate, which may rise at 500 ppm only; after 1 s (reset_after_s) 0.25 s above it, the
  // mapping is re-anchored.
  hal::TimeNs t = 1'000 * kMs;
  int i = 0;
  for (; i < 200 && link.drive.mcu_clock().counters().reanchors == 0; ++i, t += 20 * kMs) {
    link.send(1'000'000, i);
    link.read(t + kWireNs, odometry);
  }
  CHECK(link.drive.mcu_clock().counters().reanchors == 1);
  // 0.25 s above after about 250 ms of samples, then 1 s more: about 1.25 s (63 samples).
  CHECK(i >= 60);
  CHECK(i <= 66);
}
