// Fuzzes the whole engine (SAE or FE mission, every stage) fed arbitrary HAL data for 20 to 120
// ticks (up to 12 s of HAL time; a tick costs ~10 ms under the sanitizers). A fake HAL backend
// reads the fuzz bytes (cycling over them, so that a short input still drives many ticks): per
// tick a control byte picks what each device delivers (a depth frame of fuzzed ranges, NaN,
// infinities or negatives among them; IMU samples with fuzzed stamps and rates; wheel odometry
// that integrates the commands, with slip, dropouts, jumps or garbage; a stereo pair from a
// fuzzed tile; faults; the bumper; a clock jump). First byte: bit 0 FE instead of SAE, bit 1 the
// visual front-end on, bit 2 zero-velocity holds every 5 s. abort() on any violated invariant:
//  - no crash, and every command written to the base is finite and within the engine's and the
//    base's speed limits;
//  - after start-up (configure, start and the first 10 ticks) the tick loop allocates nothing
//    (the counting operator new of engine/allocation_counter.hpp, linked into this harness);
//  - work is bounded: the visual stage never exceeds visual.work_units_per_tick in a tick, and no
//    other stage does more than 64 units per cell of the map in one tick (a sanity bound: every
//    stage's slices are sized in cells or keyframes, far below it);
//  - the pose estimate stays finite.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <vector>

#include "engine/allocation_counter.hpp"
#include "engine/engine.hpp"
#include "engine/exploration_mission.hpp"
#include "fsm/missions/fe_mission.hpp"
#include "fsm/missions/sae_mission.hpp"
#include "fuzz/fuzz_engine_options.hpp"
#include "fuzz/fuzz_input.hpp"
#include "hal/hal.hpp"

using namespace sae;
using sae::fuzz::require;

namespace {

// Reads the fuzz bytes round and round (an empty input reads zeros).
class CyclingInput {
 public:
  CyclingInput(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  std::uint8_t u8() { return size_ == 0 ? 0 : data_[at_++ % size_]; }
  std::uint16_t u16() {
    const unsigned lo = u8();
    return static_cast<std::uint16_t>(lo | static_cast<unsigned>(u8()) << 8);
  }
  double real(double lo, double hi) { return lo + (hi - lo) * (u16() / 65535.0); }
  double any(double lo, double hi) {
    const std::uint8_t k = u8();
    if (k == 255) return std::nan("");
    if (k == 254) return (u8() & 1u) ? HUGE_VAL : -HUGE_VAL;
    if (k == 253) return -real(0.0, 1e6);
    if (k == 252) return real(0.0, 1e12);
    return real(lo, hi);
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t at_ = 0;
};

constexpr int kDepthWidth = 64, kDepthHeight = 4;
constexpr int kCameraWidth = 80, kCameraHeight = 60;

// What the fake devices share: the input, the clock, this tick's choices, the commanded motion.
struct FuzzState {
  explicit FuzzState(CyclingInput& input) : in(input) {}
  CyclingInput& in;
  hal::TimeNs now = 1'000'000'000;
  std::uint8_t control = 0;
  hal::BaseLimits base_limits{0.3, 1.0, 0.5, 2.0, 0.23, 0.17};
  hal::VelocityCommand executed;
  double command_linear_cap = 0.0, command_angular_cap = 0.0;
};

class FuzzClock final : public hal::Clock {
 public:
  explicit FuzzClock(FuzzState& state) : s_(state) {}
  hal::TimeNs now_ns() const override { return s_.now; }
  void sleep_until_ns(hal::TimeNs deadline_ns) override { s_.now = std::max(s_.now, deadline_ns); }

 private:
  FuzzState& s_;
};

class FuzzDepth final : public hal::DepthSensor {
 public:
  explicit FuzzDepth(FuzzState& state) : s_(state) {}
  hal::DepthSensorInfo info() const override {
    hal::DepthSensorInfo info;
    const double f = 32.0 / std::tan(30.0 * kPi / 180.0);
    info.intrinsics = {kDepthWidth, kDepthHeight, f, f, 32.0, 2.0};
    info.min_range_m = 0.2;
    info.max_range_m = 4.0;
    info.frame_rate_hz = 10.0;
    return info;
  }
  hal::ReadResult read(hal::DepthFrame& frame) override {
    CyclingInput& in = s_.in;
    if ((s_.control & 3u) == 0) return hal::ReadResult::no_new_data;
    if ((s_.control & 3u) == 1 && (in.u8() & 7u) == 0) return hal::ReadResult::fault;
    frame.stamp_ns = s_.now - static_cast<hal::TimeNs>(in.u8()) * 1'000'000;
    frame.sequence = ++sequence_;
    const double base = in.real(0.1, 5.0);
    for (int u = 0; u < frame.width_px; ++u) {
      const double value = (in.u8() & 3u) == 0 ? in.any(0.0, 6.0) : base + in.real(-0.3, 0.3);
      for (int v = 0; v < frame.height_px; ++v)
        frame.depth_m[static_cast<std::size_t>(v * frame.width_px + u)] = static_cast<float>(value);
    }
    return hal::ReadResult::new_data;
  }

 private:
  FuzzState& s_;
  std::uint32_t sequence_ = 0;
};

class FuzzImu final : public hal::Imu {
 public:
  explicit FuzzImu(FuzzState& state) : s_(state) {}
  hal::ImuInfo info() const override { return hal::ImuInfo{100.0}; }
  std::size_t read(hal::ImuSample* out, std::size_t capacity) override {
    CyclingInput& in = s_.in;
    const std::size_t wanted = ((s_.control >> 2) & 1u) != 0 ? in.u8() % 16 : 10;
    const std::size_t n = std::min(capacity, wanted);
    const bool garbage = (s_.control & 0x30u) == 0x30u;
    for (std::size_t i = 0; i < n; ++i) {
      hal::ImuSample sample;
      sample.stamp_ns = last_ns_ + static_cast<hal::TimeNs>(i + 1) * 10'000'000;
      if (garbage) sample.stamp_ns += static_cast<std::int8_t>(in.u8()) * 5'000'000;
      sample.gyro_rad_s[2] =
          garbage ? in.any(-3.0, 3.0) : s_.executed.angular_rad_s + in.real(-0.01, 0.01);
      sample.accel_m_s2[2] = garbage ? in.any(-20.0, 20.0) : 9.81;
      out[i] = sample;
    }
    if (n > 0) last_ns_ = out[n - 1].stamp_ns;
    return n;
  }

 private:
  FuzzState& s_;
  hal::TimeNs last_ns_ = 1'000'000'000;
};

// Integrates the commands into wheel distances, with the input's slip, dropouts and garbage.
class FuzzBase final : public hal::BaseDrive {
 public:
  explicit FuzzBase(FuzzState& state) : s_(state) {}
  hal::BaseLimits limits() const override { return s_.base_limits; }
  void command(const hal::VelocityCommand& c) override {
    require(std::isfinite(c.linear_m_s) && std::isfinite(c.angular_rad_s));
    require(std::fabs(c.linear_m_s) <= s_.command_linear_cap + 1e-9);
    require(std::fabs(c.angular_rad_s) <= s_.command_angular_cap + 1e-9);
    s_.executed = c;
  }
  hal::ReadResult read_odometry(hal::WheelOdometry& out) override {
    CyclingInput& in = s_.in;
    const std::uint8_t k = (s_.control >> 6) & 3u;
    if (k == 3 && (in.u8() & 3u) == 0) return hal::ReadResult::fault;
    if (k == 2 && (in.u8() & 1u) == 0) return hal::ReadResult::no_new_data;
    const double slip = k == 1 ? in.real(0.0, 1.5) : 1.0;
    const double dt = 0.1, half_base = 0.5 * s_.base_limits.wheel_base_m;
    const hal::VelocityCommand& e = s_.executed;
    odometry_.stamp_ns = s_.now;
    odometry_.left_wheel_m += slip * (e.linear_m_s - half_base * e.angular_rad_s) * dt;
    odometry_.right_wheel_m += slip * (e.linear_m_s + half_base * e.angular_rad_s) * dt;
    out = odometry_;
    if (k == 3) {  // garbage on top: jumps, NaN, infinities, stamps from the past
      out.left_wheel_m = in.any(-1.0, 1.0);
      out.right_wheel_m = in.any(-1.0, 1.0);
      out.stamp_ns = s_.now - static_cast<hal::TimeNs>(in.u16()) * 1'000'000;
    }
    return hal::ReadResult::new_data;
  }
  hal::BumperState bumper() const override {
    return hal::BumperState{(s_.control & 0x0cu) == 0x0cu};
  }

 private:
  FuzzState& s_;
  hal::WheelOdometry odometry_;
};

class FuzzStereo final : public hal::StereoCamera {
 public:
  explicit FuzzStereo(FuzzState& state) : s_(state) {}
  hal::StereoCameraInfo info() const override {
    hal::StereoCameraInfo info;
    info.intrinsics = {kCameraWidth, kCameraHeight,      60.0,
                       60.0,         kCameraWidth / 2.0, kCameraHeight / 2.0};
    info.baseline_m = 0.06;
    info.frame_rate_hz = 10.0;
    return info;
  }
  hal::ReadResult read(hal::StereoFrame& frame) override {
    CyclingInput& in = s_.in;
    if ((s_.control & 0x02u) == 0) return hal::ReadResult::no_new_data;
    if ((in.u8() & 15u) == 0) return hal::ReadResult::fault;
    frame.stamp_ns = s_.now;
    frame.sequence = ++sequence_;
    frame.exposure = in.real(0.5, 1.5);
    std::uint8_t tile[20 * 15];
    for (std::uint8_t& t : tile) t = in.u8();
    const int disparity = in.u8() % 24;
    for (int v = 0; v < frame.height_px; ++v)
      for (int u = 0; u < frame.width_px; ++u) {
        const std::size_t i = static_cast<std::size_t>(v * frame.width_px + u);
        frame.left[i] = tile[(v / 4) * 20 + u / 4];
        frame.right[i] = tile[(v / 4) * 20 + std::min(frame.width_px - 1, u + disparity) / 4];
      }
    return hal::ReadResult::new_data;
  }

 private:
  FuzzState& s_;
  std::uint32_t sequence_ = 0;
};

struct FuzzHal {
  explicit FuzzHal(CyclingInput& input)
      : state(input), clock(state), depth(state), imu(state), base(state), stereo(state) {}
  FuzzState state;
  FuzzClock clock;
  FuzzDepth depth;
  FuzzImu imu;
  FuzzBase base;
  FuzzStereo stereo;
  hal::Hal hal() { return hal::Hal{clock, depth, imu, base, stereo}; }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return 0;
  CyclingInput in(data, size);
  const std::uint8_t setup = data[0];
  const int ticks = 20 + (data[1] | data[2] << 8) % 101;

  FuzzHal fake(in);
  engine::EngineOptions options = fuzz::small_engine_options(128, 32);
  options.visual.min_store_capacity_keyframes = 16;  // at most the store (64 by default)
  options.visual.enabled = (setup & 2u) != 0;
  options.zero_velocity_period_s = (setup & 4u) != 0 ? 5.0 : 0.0;
  fsm::MissionOptions mission_options;
  mission_options.sae.max_keyframes = 128;
  fsm::SaeMission sae;
  fsm::FeMission fe;
  fsm::Mission* mission = nullptr;
  require(static_cast<bool>(engine::reserve_exploration_mission(
      (setup & 1u) != 0 ? "fe" : "sae", options.map, mission_options,
      fake.state.base_limits.footprint_radius_m, 600.0, sae, fe, mission)));
  auto engine = std::make_unique<engine::Engine>(fake.hal(), *mission);
  const Status configured = engine->configure(options);
  if (!configured) {
    std::fprintf(stderr, "engine refused the harness's configuration: %s\n",
                 configured.message().c_str());
    std::abort();
  }
  fake.state.command_linear_cap =
      std::min(options.max_linear_m_s, fake.state.base_limits.max_linear_m_s);
  fake.state.command_angular_cap =
      std::min(options.max_angular_rad_s, fake.state.base_limits.max_angular_rad_s);
  engine->start();

  const std::uint64_t cell_bound = 64 * engine->map().cell_count() + 100000;
  std::optional<engine::AllocationScope> scope;
  for (int tick = 0; tick < ticks; ++tick) {
    if (tick == 10) scope.emplace();
    fake.state.control = in.u8();
    engine->tick();
    require(std::isfinite(engine->pose().x) && std::isfinite(engine->pose().y) &&
            std::isfinite(engine->pose().yaw));
    hal::TimeNs step = 100'000'000;
    if ((fake.state.control & 0x3cu) == 0x3cu)
      step += static_cast<hal::TimeNs>(in.u8()) * 20'000'000;
    fake.state.now += step;
    if (engine->state() == engine::EngineState::stopped) break;
  }
  if (scope && engine::allocation_counting_enabled()) require(scope->allocations() == 0);
  const engine::TickStatistics& statistics = engine->statistics();
  require(statistics.max_stage_work_units(engine::TickStage::visual) <=
          options.visual.work_units_per_tick);
  for (std::size_t s = 0; s < engine::kTickStageCount; ++s) {
    const auto stage = static_cast<engine::TickStage>(s);
    if (stage != engine::TickStage::visual)
      require(statistics.max_stage_work_units(stage) <= cell_bound);
  }
  return 0;
}
