// The tick loop allocates nothing under faults either: every simulator fault at once (camera
// captures lost and a blackout, IMU spikes, saturation and dropout, a slipping wheel, depth
// dropouts, max-range bursts and a silent spell that trips the watchdog, a kidnap, clock jumps)
// and the wrong-candidate test seam, through the engine's run() so the clock's jumps apply.
#include <catch2/catch.hpp>

#include "engine/allocation_counter.hpp"
#include "tests/engine_fixture.hpp"

using namespace sae;

namespace {
struct Counter final : engine::TickObserver {
  void after_tick(hal::TimeNs) override { ++ticks; }
  std::uint64_t ticks = 0;
};
}  // namespace

TEST_CASE("zero heap allocations per tick under every fault") {
  REQUIRE(engine::allocation_counting_enabled());
  sim::FaultOptions faults;
  faults.stereo_drop_probability = 0.1;
  faults.stereo_fault = {10.0, 15.0};
  faults.imu_spike_probability = 0.01;
  faults.imu_saturation = {20.0, 22.0};
  faults.imu_dropout = {25.0, 26.0};
  faults.wheel_slip = {30.0, 40.0};
  faults.depth_dropout_probability = 0.1;
  faults.depth_max_range_probability = 0.02;
  faults.depth_max_range = {45.0, 47.0};
  faults.depth_fault = {50.0, 53.0};
  faults.kidnap_at_s = 60.0;
  faults.clock_jump = {70.0, 90.0};
  engine::EngineOptions options;
  options.visual.test_wrong_candidate_fraction = 0.05;
  test::SimulatedRobot robot;
  REQUIRE(robot.build(1, 5, 1.0, options, faults));
  std::vector<Point2> laps;  // the tour twice: still driving when the run ends
  for (int lap = 0; lap < 2; ++lap) laps.insert(laps.end(), robot.tour.begin(), robot.tour.end());
  REQUIRE(robot.route.set_route(laps.data(), laps.size()));
  robot.engine->run(5.0);  // warm-up: calibration, first plan, first snapshots
  Counter counter;
  engine::AllocationScope scope;
  robot.engine->run(115.0, &counter);
  // Read before anything of Catch's (its messages allocate).
  const std::uint64_t allocations = scope.allocations(), bytes = scope.bytes();
  const engine::EngineCounters& c = robot.engine->counters();
  INFO("engine " << engine::to_string(robot.engine->state()) << " at "
                 << hal::to_seconds(robot.sim.now_ns()) << " s");
  CHECK(counter.ticks > 700);  // the jumps skip 100 ticks; the route may end early
  CHECK(robot.sim.fault_counters().kidnaps == 1);
  CHECK(c.clock_jumps == 20);
  CHECK(c.watchdog_stops >= 2);  // the IMU dropout and the silent depth sensor
  CHECK(c.imu_samples_rejected > 0);
  CHECK(c.camera_frames_missing > 0);
  CHECK(c.depth_frames_max_range > 0);
  CHECK(allocations == 0);
  CHECK(bytes == 0);
}
