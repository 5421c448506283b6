#include <catch2/catch.hpp>

#include "engine/allocation_counter.hpp"
#include "engine/engine_options.hpp"
#include "fsm/missions/mission_options.hpp"
#include "hal/support/declared_ranges.hpp"

using namespace sae;

// validate() runs at start-up; its range half reads a declaration through scopes that hold no heap
// memory, so that it could run anywhere.
TEST_CASE("checking the declared ranges of valid options allocates nothing") {
  const engine::EngineOptions engine;
  const fsm::MissionOptions mission;
  ValidationReport report("run");
  engine::AllocationScope scope;
  check_declared_ranges(engine, report, "");
  check_declared_ranges(mission, report, "");
  check_declared_ranges(engine.odometry_calibration, report, "odometry_calibration");
  CHECK(scope.allocations() == 0);
  CHECK(report.status());
}
