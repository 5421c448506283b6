#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "algos/estimation/dead_reckoning.hpp"
#include "tests/dead_reckoning_cases.hpp"

using namespace sae;
using namespace sae::algos;

namespace {
hal::WheelOdometry wheels(double t_s, double left_m, double right_m) {
  return {hal::from_seconds(t_s), left_m, right_m};
}
// The by-hand cases' 0.2 m wheel base, the gyro bias estimated over `gyro_calibration_s`.
DeadReckoningOptions small_base(double gyro_calibration_s) {
  DeadReckoningOptions o;
  o.wheel_base_m = 0.2;
  o.gyro_calibration_s = gyro_calibration_s;
  return o;
}
}  // namespace

TEST_CASE("encoder-only dead reckoning: straight line and a constant-curvature arc by hand") {
  DeadReckoningOptions o = test::by_hand_dead_reckoning();
  DeadReckoning dr;
  REQUIRE(dr.configure(o));
  REQUIRE(dr.calibrated());
  dr.update(wheels(0.0, 0.0, 0.0), true, nullptr, 0);
  dr.update(wheels(1.0, 1.0, 1.0), true, nullptr, 0);
  CHECK(dr.pose().x == Approx(1.0));
  CHECK(dr.pose().y == Approx(0.0).margin(1e-12));
  CHECK(dr.linear_velocity_m_s() == Approx(1.0));
  // dl = 0.9, dr = 1.1 -> step 1 m, turn (1.1 - 0.9) / 0.2 = 1 rad, midpoint heading 0.5 rad.
  dr.update(wheels(2.0, 1.9, 2.1), true, nullptr, 0);
  CHECK(dr.pose().x == Approx(1.0 + std::cos(0.5)));
  CHECK(dr.pose().y == Approx(std::sin(0.5)));
  CHECK(dr.pose().yaw == Approx(1.0));
  CHECK(dr.distance_m() == Approx(2.0));
  CHECK(dr.rotation_rad() == Approx(1.0));
}

TEST_CASE("gyro heading with the bias estimated while standing still") {
  DeadReckoning dr;
  REQUIRE(dr.configure(small_base(1.0)));
  std::vector<hal::ImuSample> samples;
  // 1.0 s of stationary samples at 100 Hz reading a 0.01 rad/s bias.
  for (int i = 0; i <= 100; ++i) {
    hal::ImuSample s;
    s.stamp_ns = hal::from_seconds(0.01 * i);
    s.gyro_rad_s[2] = 0.01;
    samples.push_back(s);
  }
  CHECK(dr.calibrate(samples.data(), samples.size()));
  CHECK(dr.gyro_bias_rad_s() == Approx(0.01));
  dr.update(wheels(1.0, 0.0, 0.0), true, nullptr, 0);
  // Turning in place at 0.5 rad/s (gyro reads 0.51) for 1 s; the encoders claim a different turn,
  // which the gyro overrides.
  samples.clear();
  for (int i = 1; i <= 100; ++i) {
    hal::ImuSample s;
    s.stamp_ns = hal::from_seconds(1.0 + 0.01 * i);
    s.gyro_rad_s[2] = 0.51;
    samples.push_back(s);
  }
  CHECK(dr.update(wheels(2.0, -0.1, 0.1), true, samples.data(), samples.size()) ==
        DeadReckoningHealth::ok);
  CHECK(dr.pose().yaw == Approx(0.5));
  CHECK(dr.pose().x == Approx(0.0).margin(1e-12));
  CHECK(dr.angular_velocity_rad_s() == Approx(0.5));
}

TEST_CASE("implausible encoder and gyro readings are faults, not motion") {
  DeadReckoningOptions o;
  o.gyro_calibration_s = 0.0;
  DeadReckoning dr;
  REQUIRE(dr.configure(o));
  dr.update(wheels(0.0, 0.0, 0.0), true, nullptr, 0);
  CHECK(dr.update(wheels(0.1, 5.0, 5.0), true, nullptr, 0) == DeadReckoningHealth::encoder_fault);
  CHECK(dr.pose().x == 0.0);
  // The next good reading continues from the last good one.
  dr.update(wheels(0.2, 0.1, 0.1), true, nullptr, 0);
  CHECK(dr.pose().x == Approx(0.1));
  hal::ImuSample bad;
  bad.stamp_ns = hal::from_seconds(0.3);
  bad.gyro_rad_s[2] = std::nan("");
  CHECK(dr.update(wheels(0.3, 0.1, 0.1), true, &bad, 1) == DeadReckoningHealth::gyro_fault);
  CHECK(std::isfinite(dr.pose().yaw));
  DeadReckoningOptions invalid;
  invalid.wheel_base_m = -1.0;
  CHECK_FALSE(dr.configure(invalid));
}

TEST_CASE("zero-velocity update: the bias is re-estimated while the base stands still later") {
  DeadReckoningOptions o = small_base(1.0);
  o.stationary_settle_s = 0.3;
  o.stationary_min_s = 0.5;
  DeadReckoning dr;
  REQUIRE(dr.configure(o));
  const auto batch = [](double from_s, double to_s, double rate) {
    std::vector<hal::ImuSample> samples;
    for (double t = from_s; t <= to_s + 1e-9; t += 0.01) {
      hal::ImuSample s;
      s.stamp_ns = hal::from_seconds(t);
      s.gyro_rad_s[2] = rate;
      samples.push_back(s);
    }
    return samples;
  };
  auto samples = batch(0.0, 1.0, 0.01);
  REQUIRE(dr.calibrate(samples.data(), samples.size()));
  REQUIRE(dr.gyro_bias_rad_s() == Approx(0.01));
  dr.update(wheels(1.0, 0.0, 0.0), true, nullptr, 0);
  // The bias wanders to 0.02 rad/s; the base moves for 1 s (no update may happen while moving).
  samples = batch(1.01, 2.0, 0.02);
  dr.update(wheels(2.0, 0.5, 0.5), true, samples.data(), samples.size());
  CHECK(dr.gyro_bias_rad_s() == Approx(0.01));
  CHECK(dr.bias_updates() == 0);
  // Standing still, 0.1 s per update: the encoders read no motion from t = 2.1 s. Samples before
  // the settle time (2.1 + 0.3 s) are ignored; once the rest span 0.5 s the bias is their mean.
  double t = 2.0;
  for (int i = 0; i < 6; ++i) {
    samples = batch(t + 0.01, t + 0.1, 0.02);
    t += 0.1;
    dr.update(wheels(t, 0.5, 0.5), true, samples.data(), samples.size());
  }
  CHECK(dr.gyro_bias_rad_s() == Approx(0.01));  // only 0.2 s settled so far (2.4 .. 2.6)
  for (int i = 0; i < 4; ++i) {
    samples = batch(t + 0.01, t + 0.1, 0.02);
    t += 0.1;
    dr.update(wheels(t, 0.5, 0.5), true, samples.data(), samples.size());
  }
  CHECK(dr.gyro_bias_rad_s() == Approx(0.02));
  CHECK(dr.bias_updates() == 1);
  // Standing still with the corrected bias, the heading no longer drifts.
  const double yaw = dr.pose().yaw;
  samples = batch(t + 0.01, t + 1.0, 0.02);
  dr.update(wheels(t + 1.0, 0.5, 0.5), true, samples.data(), samples.size());
  CHECK(dr.pose().yaw == Approx(yaw).margin(1e-12));
  // stationary_min_s = 0 switches zero-velocity updates off.
  o.stationary_min_s = 0.0;
  DeadReckoning off;
  REQUIRE(off.configure(o));
  samples = batch(0.0, 1.0, 0.01);
  REQUIRE(off.calibrate(samples.data(), samples.size()));
  off.update(wheels(1.0, 0.0, 0.0), true, nullptr, 0);
  for (double s = 1.0; s < 3.0; s += 0.1) {
    samples = batch(s + 0.01, s + 0.1, 0.03);
    off.update(wheels(s + 0.1, 0.0, 0.0), true, samples.data(), samples.size());
  }
  CHECK(off.gyro_bias_rad_s() == Approx(0.01));
}

namespace {
// A 0.1 s batch of ten 100 Hz gyro samples from start_s + 0.01, each reading rate(i).
template <typename Rate>
std::vector<hal::ImuSample> batch(double start_s, Rate rate) {
  std::vector<hal::ImuSample> out;
  for (int i = 1; i <= 10; ++i) {
    hal::ImuSample s;
    s.stamp_ns = hal::from_seconds(start_s + 0.01 * i);
    s.gyro_rad_s[2] = rate(i);
    out.push_back(s);
  }
  return out;
}
// A base turning in place at 0.5 rad/s for 1 s: encoders (wheel base 0.2 m, +-0.05 m a second)
// agree with the gyro; `spike(tick, i)` is added to sample i of batch `tick`.
template <typename Spike>
DeadReckoning turn_in_place(Spike spike, const DeadReckoningOptions& o) {
  DeadReckoning dr;
  REQUIRE(dr.configure(o));
  dr.update(wheels(0.0, 0.0, 0.0), true, nullptr, 0);
  for (int tick = 0; tick < 10; ++tick) {
    const double t = 0.1 * tick;
    const auto samples = batch(t, [&](int i) { return 0.5 + spike(tick, i); });
    dr.update(wheels(t + 0.1, -0.005 * (tick + 1), 0.005 * (tick + 1)), true, samples.data(),
              samples.size());
  }
  return dr;
}
}  // namespace

TEST_CASE("gyro spikes inside the range, a step the wheels do not make, are rejected and counted") {
  DeadReckoningOptions o = small_base(0.0);
  o.gyro_full_scale_rad_s = 8.7;  // 500 deg/s: a 3 rad/s spike is well inside it
  const DeadReckoning clean = turn_in_place([](int, int) { return 0.0; }, o);
  CHECK(clean.gyro_samples_rejected() == 0);
  CHECK(clean.gyro_samples_spiking() == 0);
  // The first sample has no predecessor: 9.9 of the 10 intervals of 0.01 s integrate.
  CHECK(clean.pose().yaw == Approx(0.5 * 0.99));

  // Three lone spikes of +3 rad/s (and one of -3): each would add 0.03 rad of heading.
  const auto lone_spikes = [](int tick, int i) {
    if ((tick == 2 || tick == 5 || tick == 8) && i == 4) return 3.0;
    if (tick == 7 && i == 9) return -3.0;
    return 0.0;
  };
  const DeadReckoning spiked = turn_in_place(lone_spikes, o);
  CHECK(spiked.gyro_samples_spiking() == 4);
  CHECK(spiked.gyro_samples_rejected() == 4);
  CHECK(spiked.gyro_samples_saturated() == 0);
  // Bridged by the next sample at the same true rate: the heading is the clean run's.
  CHECK(spiked.pose().yaw == Approx(clean.pose().yaw).epsilon(1e-12));

  // Off, the same spikes are integrated: three of +0.03 rad and one of -0.03 rad.
  DeadReckoningOptions off = o;
  off.max_gyro_step_rad_s = 0.0;
  const DeadReckoning unchecked = turn_in_place(lone_spikes, off);
  CHECK(unchecked.gyro_samples_spiking() == 0);
  CHECK(unchecked.pose().yaw == Approx(clean.pose().yaw + 0.06));
}

TEST_CASE("a real step of the gyro rate is kept: the wheels make it too, or it lasts") {
  DeadReckoningOptions o = small_base(0.0);
  o.stationary_min_s = 0.0;
  // A jolt: standing, then turning at 2.5 rad/s at once, the encoders turning with it
  // (+-0.025 m in 0.1 s over a 0.2 m wheel base).
  DeadReckoning dr;
  REQUIRE(dr.configure(o));
  dr.update(wheels(0.0, 0.0, 0.0), true, nullptr, 0);
  auto samples = batch(0.0, [](int) { return 0.0; });
  dr.update(wheels(0.1, 0.0, 0.0), true, samples.data(), samples.size());
  samples = batch(0.1, [](int) { return 2.5; });
  dr.update(wheels(0.2, -0.025, 0.025), true, samples.data(), samples.size());
  CHECK(dr.gyro_samples_rejected() == 0);
  CHECK(dr.pose().yaw == Approx(0.25));

  // The encoders silent (no new reading): a lasting step of 3 rad/s is rejected three samples
  // running (max_gyro_spike_samples), then accepted, and stays accepted.
  DeadReckoning silent;
  REQUIRE(silent.configure(o));
  silent.update(wheels(0.0, 0.0, 0.0), true, nullptr, 0);
  samples = batch(0.0, [](int) { return 0.0; });
  silent.update(wheels(0.1, 0.0, 0.0), true, samples.data(), samples.size());
  samples = batch(0.1, [](int) { return 3.0; });
  silent.update(wheels(0.1, 0.0, 0.0), false, samples.data(), samples.size());
  CHECK(silent.gyro_samples_spiking() == 3);
  samples = batch(0.2, [](int) { return 3.0; });
  silent.update(wheels(0.1, 0.0, 0.0), false, samples.data(), samples.size());
  CHECK(silent.gyro_samples_spiking() == 3);
  // The accepted samples from 0.14 s on: the first spans the 0.04 s since 0.10 s (within the
  // 0.05 s bridge), so 0.1 s at 3 rad/s from 0.10 to 0.20 s and 0.1 s more.
  CHECK(silent.pose().yaw == Approx(0.6));
}

namespace {
// A 3 s turn in place at 0.5 rad/s (30 updates of 0.1 s; wheel base 0.2 m, so each encoder moves
// 0.005 m an update), the gyro reading the true rate; the left encoder reads `left_scale` of its
// travel, and from update `stall_from` on stays where it is.
DeadReckoning turn_with_left_encoder(double left_scale, int stall_from,
                                     const DeadReckoningOptions& o) {
  DeadReckoning dr;
  REQUIRE(dr.configure(o));
  dr.update(wheels(0.0, 0.0, 0.0), true, nullptr, 0);
  double left_m = 0.0;
  for (int tick = 0; tick < 30; ++tick) {
    const double t = 0.1 * tick;
    if (tick < stall_from) left_m -= 0.005 * left_scale;
    const auto samples = batch(t, [](int) { return 0.5; });
    dr.update(wheels(t + 0.1, left_m, 0.005 * (tick + 1)), true, samples.data(), samples.size());
  }
  return dr;
}
}  // namespace

TEST_CASE("a stalled encoder in a slow turn in place is caught by the summed disagreement") {
  DeadReckoningOptions o = small_base(0.0);
  o.wheel_slip_window_turn_rad = 0.06;  // off by default (DeadReckoningOptions)
  // Stalled from update 10: the encoders then turn 0.025 rad an update against the gyro's 0.05,
  // under the 0.03 rad tick threshold, and each update moves the base centre by half the right
  // wheel's 0.005 m although it turns in place.
  DeadReckoningOptions tick_rule_only = o;
  tick_rule_only.wheel_slip_window_turn_rad = 0.0;
  CHECK(DeadReckoningOptions{}.wheel_slip_window_turn_rad == 0.0);
  const DeadReckoning unguarded = turn_with_left_encoder(1.0, 10, tick_rule_only);
  CHECK(unguarded.wheel_slips() == 0);
  CHECK(unguarded.distance_m() == Approx(20 * 0.0025));

  // Summed over the last 10 updates the disagreement is 0.025, 0.05 and 0.075 rad after the
  // first three stalled updates: over 0.06 at the third. From then on each update's translation
  // comes from the right wheel with the gyro's turn, 0.005 - 0.05 * 0.1 = 0: only the first two
  // stalled updates' 0.0025 m each go through.
  const DeadReckoning guarded = turn_with_left_encoder(1.0, 10, o);
  CHECK(guarded.wheel_slips() == 18);
  CHECK(guarded.distance_m() == Approx(0.005).margin(1e-9));
  CHECK(guarded.pose().yaw == Approx(unguarded.pose().yaw).epsilon(1e-12));  // the gyro's

  // Driving straight at 0.2 m/s with the left encoder frozen from update 10: the encoders turn
  // 0.1 rad an update (the tick rule); the frozen one is the wrong one, so each update moves
  // 0.02 m as the right wheel says, not the 0.01 m of their mean nor the 0 of the smaller.
  {
    DeadReckoning straight;
    REQUIRE(straight.configure(o));
    straight.update(wheels(0.0, 0.0, 0.0), true, nullptr, 0);
    for (int tick = 0; tick < 30; ++tick) {
      const double t = 0.1 * tick;
      const auto samples = batch(t, [](int) { return 0.0; });
      straight.update(wheels(t + 0.1, 0.02 * std::min(tick + 1, 10), 0.02 * (tick + 1)), true,
                      samples.data(), samples.size());
    }
    // The tick rule would need 3 updates in a row; the window's sum passes 0.06 rad with the
    // first (0.1 rad), so every stalled update is corrected.
    CHECK(straight.wheel_slips() == 20);
    CHECK(straight.distance_m() == Approx(30 * 0.02));
    CHECK(straight.pose().y == Approx(0.0).margin(1e-12));
  }

  // A fault-free turn whose left wheel reads 1.5 % over (its scale not yet calibrated): 0.000375
  // rad an update against the gyro, 0.00375 rad over the window, never a slip.
  const DeadReckoning scaled = turn_with_left_encoder(1.015, 1000, o);
  CHECK(scaled.wheel_slips() == 0);
}
