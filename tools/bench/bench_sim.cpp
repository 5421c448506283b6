// Simulation backend cost per 100 ms engine tick (physics at 200 Hz, IMU at 100 Hz, one depth
// frame at 10 Hz) on a ~280 m^2 generated home, with heap allocations counted inside the ticks.
#include <cstdio>
#include <vector>

#include "engine/allocation_counter.hpp"
#include "platform/sim/sim_backend.hpp"
#include "tools/bench/support.hpp"
#include "tools/common/process_memory.hpp"

int main() {
  sae::sim::HomeGeneratorOptions home;
  home.min_area_m2 = 254.0;  // target area is drawn from [256, 278] m^2
  home.max_area_m2 = 280.0;
  sae::sim::World world;
  const double generate_start = sae::bench::host_time_ms();
  sae::Status status = sae::sim::generate_home(7, home, world);
  const double generate_ms = sae::bench::host_time_ms() - generate_start;
  if (!status) {
    std::printf("generate_home failed: %s\n", status.message().c_str());
    return 1;
  }
  std::printf("world %s: %d x %d cells, free area %.1f m^2, generated in %.1f ms\n",
              world.name.c_str(), world.width, world.height, world.free_area_m2(), generate_ms);

  sae::sim::SimBackend sim;
  const double init_start = sae::bench::host_time_ms();
  status = sim.init(world, sae::sim::SimOptions{}, 1);
  const double init_ms = sae::bench::host_time_ms() - init_start;
  if (!status) {
    std::printf("init failed: %s\n", status.message().c_str());
    return 1;
  }
  std::printf("init %.1f ms, bytes_required %zu\n", init_ms,
              sae::sim::SimBackend::bytes_required(sae::sim::SimOptions{}, world));
  auto hal = sim.hal();
  sae::hal::DepthFrame frame;
  frame.allocate(hal.depth.info().intrinsics);
  sae::hal::ImuSample samples[64];
  sae::Random steering(3);

  const int ticks = 3000;  // 300 s of simulated time
  std::vector<double> tick_ms;
  tick_ms.reserve(ticks);
  std::uint64_t allocations = 0;
  double depth_checksum = 0.0;
  double turn_rad_s = 0.0;
  for (int tick = 0; tick < ticks; ++tick) {
    // Wander: forward, turn away after bumping, new heading rate every 2 s.
    const bool bumped = hal.drive.bumper().pressed;
    if (tick % 20 == 0) turn_rad_s = steering.uniform(-0.8, 0.8);
    const sae::hal::VelocityCommand command{bumped ? 0.0 : 0.3, bumped ? 1.0 : turn_rad_s};
    sae::engine::AllocationScope scope;
    const double start = sae::bench::host_time_ms();
    hal.drive.command(command);
    hal.clock.sleep_until_ns(hal.clock.now_ns() + sae::hal::kNsPerSecond / 10);
    sae::hal::WheelOdometry odometry;
    hal.drive.read_odometry(odometry);
    while (hal.imu.read(samples, 64) == 64) {
    }
    if (hal.depth.read(frame) == sae::hal::ReadResult::new_data)
      depth_checksum += frame.depth_m[80];
    tick_ms.push_back(sae::bench::host_time_ms() - start);
    allocations += scope.allocations();
  }
  sae::bench::print_row("sim tick (physics+imu+depth, 100 ms simulated)",
                        sae::bench::summarize(tick_ms), "ms");
  std::printf("allocations in ticks: %llu (counting %s)\n",
              static_cast<unsigned long long>(allocations),
              sae::engine::allocation_counting_enabled() ? "on" : "off");
  std::printf("distance %.1f m, collisions %llu, depth checksum %.3f\n", sim.distance_travelled_m(),
              static_cast<unsigned long long>(sim.collisions()), depth_checksum);
  std::printf("peak memory: %.1f MiB\n",
              static_cast<double>(sae::tools::peak_memory_bytes()) / (1024.0 * 1024.0));
  return 0;
}
