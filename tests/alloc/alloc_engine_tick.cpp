// Proves that after start-up the tick loop (engine, fsm, algos, and the simulated HAL behind it)
// allocates nothing: the global operator new is replaced by a counter in this executable.
#include <catch2/catch.hpp>

#include "engine/allocation_counter.hpp"
#include "tests/engine_fixture.hpp"

using namespace sae;

TEST_CASE("zero heap allocations per tick after warm-up") {
  REQUIRE(engine::allocation_counting_enabled());
  test::SimulatedRobot robot;
  REQUIRE(robot.build(1, 5, 1.0));
  robot.engine->start();
  robot.step(50);  // warm-up: calibration, first plan, first snapshots
  engine::AllocationScope scope;
  robot.step(3000);  // 5 minutes of driving, mapping, keyframes, snapshots
  CHECK(robot.sim.distance_travelled_m() > 20.0);
  CHECK(robot.engine->keyframes().size() > 50);
  CHECK(scope.allocations() == 0);
  CHECK(scope.bytes() == 0);
}
