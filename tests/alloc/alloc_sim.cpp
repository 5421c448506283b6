// The simulation runs inside the engine's zero-allocation tick: after init(), every hal call
// (command, reads, bumper, sleep_until_ns) must stay off the heap. This executable counts
// operator new through sae_counting_new (tests/alloc/ executables link it; built without
// sanitizers only).
#include <atomic>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <memory>
#include <new>

#include "engine/allocation_counter.hpp"
#include "platform/sim/sim_backend.hpp"
#include "tests/alloc/counter_check.hpp"

TEST_CASE("no heap allocation in hal calls after init, through collisions and faults") {
  sae::sim::World world;
  REQUIRE(sae::sim::generate_home(2, {}, world).is_ok());
  sae::sim::SimOptions options;
  options.faults.depth_blackout = {3.0, 4.0};
  options.faults.depth_fault = {5.0, 6.0};
  options.faults.gyro_stuck = {7.0, 8.0};
  options.faults.odometry_fault = {9.0, 10.0};
  options.imu.queue_capacity = 8;  // overflows every tick: the drop path is exercised too
  sae::sim::SimBackend sim;
  REQUIRE(sim.init(world, options, 4).is_ok());
  auto hal = sim.hal();
  sae::hal::DepthFrame frame;
  frame.allocate(hal.depth.info().intrinsics);
  sae::hal::StereoFrame stereo;
  stereo.allocate(hal.stereo.info().intrinsics);
  sae::hal::ImuSample samples[4];
  sae::hal::WheelOdometry odometry;
  std::uint64_t new_data = 0;
  const std::uint64_t before = sae::test::allocations_so_far();
  for (int tick = 0; tick < 600; ++tick) {
    const bool bumped = hal.drive.bumper().pressed;
    hal.drive.command({bumped ? 0.0 : 0.3, bumped ? 1.0 : 0.3 * ((tick / 30) % 3 - 1)});
    hal.clock.sleep_until_ns(hal.clock.now_ns() + sae::hal::kNsPerSecond / 10);
    new_data += hal.drive.read_odometry(odometry) == sae::hal::ReadResult::new_data;
    new_data += hal.imu.read(samples, 4);
    new_data += hal.depth.read(frame) == sae::hal::ReadResult::new_data;
    new_data += hal.stereo.read(stereo) == sae::hal::ReadResult::new_data;
    (void)hal.depth.info();
    (void)hal.drive.limits();
  }
  const std::uint64_t allocations = sae::test::allocations_so_far() - before;
  CHECK(allocations == 0u);
  CHECK(new_data > 600u * 5u);
  CHECK(sim.collisions() > 0u);  // the contact path ran
  CHECK(sim.imu_overflow_count() > 0u);
}
