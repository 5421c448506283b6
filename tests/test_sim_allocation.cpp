// The simulation runs inside the engine's zero-allocation tick: after init(), every hal call
// (command, reads, bumper, sleep_until_ns) must stay off the heap. This executable counts
// operator new itself (tests do not link sae_counting_new).
#include <atomic>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <memory>
#include <new>

#include "platform/sim/sim_backend.hpp"

namespace {
std::atomic<std::uint64_t> g_allocations{0};
}

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

TEST_CASE("the counter sees an allocation") {
  const std::uint64_t before = g_allocations.load();
  auto p = std::make_unique<int>(3);
  CHECK(g_allocations.load() == before + 1);
}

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
  const std::uint64_t before = g_allocations.load();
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
  const std::uint64_t allocations = g_allocations.load() - before;
  CHECK(allocations == 0u);
  CHECK(new_data > 600u * 5u);
  CHECK(sim.collisions() > 0u);  // the contact path ran
  CHECK(sim.imu_overflow_count() > 0u);
}
