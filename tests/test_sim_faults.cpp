// The simulator's fault model alone (platform/sim/fault_model.hpp): the clock-jump schedule, the
// settings parser, and that the random faults draw from their own stream (a fault-free run's
// sensor data does not change when a fault's probability does elsewhere).
#include <catch2/catch.hpp>
#include <limits>

#include "platform/sim/sim_backend.hpp"
#include "tests/declared_range_list.hpp"

using namespace sae;

TEST_CASE("clock jumps: one per jump time of the window, landing past the deadline") {
  sim::FaultOptions options;
  options.clock_jump = {1.0, 3.0};
  options.clock_jump_every_s = 1.0;
  options.clock_jump_s = 0.5;
  sim::FaultModel model;
  model.reset(options, 1);
  const hal::TimeNs tick = hal::from_seconds(0.1);
  hal::TimeNs now = 0;
  std::uint64_t jumps = 0;
  while (now < hal::from_seconds(5.0)) {
    const hal::TimeNs deadline = now + tick;
    const hal::TimeNs target = model.clock_target(now, deadline);
    if (target != deadline) {
      ++jumps;
      CHECK(target == deadline + hal::from_seconds(0.5));
    }
    now = target;
  }
  // Jump times 1.0 and 2.0 s (3.0 is the window's open end).
  CHECK(jumps == 2);
  CHECK(model.counters().clock_jumps == 2);
}

TEST_CASE("fault settings: every key parses, bad ones are refused with the key named") {
  sim::FaultOptions options;
  CHECK(sim::apply_fault_setting("stereo_drop_probability", "0.1", options, "--set").is_ok());
  CHECK(options.stereo_drop_probability == 0.1);
  CHECK(sim::apply_fault_setting("depth_blackout.start_s", "3", options, "--set").is_ok());
  CHECK(sim::apply_fault_setting("depth_blackout.end_s", "8.5", options, "--set").is_ok());
  CHECK(options.depth_blackout.start_s == 3.0);
  CHECK(options.depth_blackout.end_s == 8.5);
  CHECK(sim::apply_fault_setting("wheel_slip_region.max_y_m", "2", options, "--set").is_ok());
  CHECK(options.wheel_slip_region.max_y_m == 2.0);
  CHECK(sim::apply_fault_setting("wheel_slip_wheel", "right", options, "--set").is_ok());
  CHECK(options.wheel_slip_wheel == 1);
  const Status unknown = sim::apply_fault_setting("no_such_fault", "1", options, "--set x");
  CHECK(!unknown);
  CHECK(unknown.message().find("sim.faults.no_such_fault") != std::string::npos);
  const Status bad = sim::apply_fault_setting("imu_spike_probability", "often", options, "--set");
  CHECK(!bad);
  CHECK(bad.message().find("not a finite number") != std::string::npos);
  CHECK(!sim::apply_fault_setting("wheel_slip_wheel", "middle", options, "--set"));
  options.stereo_drop_probability = 1.5;
  const Status invalid = options.validate();
  CHECK(!invalid);
  CHECK(invalid.message() ==
        "FaultOptions options invalid: sim.faults.stereo_drop_probability = 1.5 probability is "
        "outside [0, 1] probability");
  options.stereo_drop_probability = 0.1;
  options.gyro_stuck.end_s = std::numeric_limits<double>::infinity();
  CHECK(options.validate().message() ==
        "FaultOptions options invalid: sim.faults.gyro_stuck window must be finite (s)");
  // Every listed key reads back.
  const std::string keys = sim::fault_setting_keys(sim::FaultOptions{});
  CHECK(keys.find("sim.faults.clock_jump.start_s = 0") != std::string::npos);
  CHECK(keys.find("sim.faults.kidnap_at_s = -1") != std::string::npos);
}

TEST_CASE("random faults draw from their own stream: other sensors' data is unchanged") {
  sim::World world;
  REQUIRE(sim::generate_home(1, {}, world));
  const auto run = [&](double drop_probability, std::vector<float>& depth, double& gyro_sum) {
    sim::SimOptions options;
    options.faults.stereo_drop_probability = drop_probability;
    options.faults.imu_spike_probability = 0.0;
    sim::SimBackend sim;
    REQUIRE(sim.init(world, options, 7));
    hal::Hal hal = sim.hal();
    hal::DepthFrame frame;
    frame.allocate(hal.depth.info().intrinsics);
    hal::StereoFrame stereo;
    stereo.allocate(hal.stereo.info().intrinsics);
    hal::ImuSample samples[64];
    gyro_sum = 0.0;
    for (int tick = 0; tick < 100; ++tick) {
      hal.drive.command({0.2, 0.3});
      hal.clock.sleep_until_ns(hal.clock.now_ns() + hal::from_seconds(0.1));
      const std::size_t n = hal.imu.read(samples, 64);
      for (std::size_t i = 0; i < n; ++i) gyro_sum += samples[i].gyro_rad_s[2];
      (void)hal.stereo.read(stereo);
      if (hal.depth.read(frame) == hal::ReadResult::new_data)
        depth.insert(depth.end(), frame.depth_m.begin(), frame.depth_m.end());
    }
    return sim.fault_counters().stereo_frames_dropped;
  };
  std::vector<float> depth_clean, depth_faulty;
  double gyro_clean = 0.0, gyro_faulty = 0.0;
  CHECK(run(0.0, depth_clean, gyro_clean) == 0);
  CHECK(run(0.5, depth_faulty, gyro_faulty) > 20);
  CHECK(depth_clean == depth_faulty);
  CHECK(gyro_clean == gyro_faulty);
}

TEST_CASE("every range the fault settings declare is enforced by validate(), naming the key") {
  test::DeclaredRangeList ranges;
  sim::FaultOptions defaults;
  defaults.declare_settings(SettingsScope(ranges).scope("sim").scope("faults"));
  REQUIRE(defaults.validate());
  CHECK(ranges.settings().size() == 9);
  for (const test::OutOfRangeSetting& setting : ranges.settings()) {
    INFO(setting.key << " = " << setting.value);
    sim::FaultOptions options;
    REQUIRE(sim::apply_fault_setting(setting.key.substr(std::string("sim.faults.").size()),
                                     setting.value, options, "test"));
    const Status s = options.validate();
    REQUIRE_FALSE(s);
    CHECK(s.message().find(setting.key + " = " + setting.value) != std::string::npos);
  }
}
