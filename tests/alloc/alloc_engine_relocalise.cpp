// No heap allocation per tick while the engine localises in a saved map as navigation does
// (issue 15): guided relocalisation of every keyframe, the lost state's sweeps, and each
// relocalisation applied to the live pose. A first run saves its map; a second run (another seed)
// loads it and is counted over 1500 ticks after warm-up.
#include <catch2/catch.hpp>

#include "engine/allocation_counter.hpp"
#include "tests/engine_fixture.hpp"
#include "tests/support.hpp"

using namespace sae;

TEST_CASE("zero heap allocations per tick while relocalising in a saved map with corrections") {
  REQUIRE(engine::allocation_counting_enabled());
  const std::string path = test::temporary_dir("alloc-reloc") + "/home.saemap";
  engine::EngineOptions options;
  {
    test::SimulatedRobot robot;
    REQUIRE(robot.build(1, 4, 1.0, options));
    robot.engine->start();
    robot.step(2000);
    REQUIRE(algos::map_file::save_map(robot.map_view(), path));
  }
  algos::map_file::LoadedMap map;
  REQUIRE(test::load_engine_map(path, options, map));

  options.relocalisation.guided_search = true;
  options.relocalisation.correct_pose = true;
  options.visual.loop_closure_enabled = false;
  test::SimulatedRobot robot;
  REQUIRE(robot.build(1, 9, 1.0, options, sim::FaultOptions{}, &map));
  engine::Engine& navigating = *robot.engine;
  navigating.start();
  robot.step(50);
  engine::AllocationScope scope;
  robot.step(1500);
  // Read before any INFO or CHECK: Catch's messages allocate.
  const std::uint64_t allocations = scope.allocations(), bytes = scope.bytes();
  const auto& c = navigating.relocaliser().counters();
  INFO(c.queries << " queries, " << c.relocalised << " relocalised, " << c.lost_queries
                 << " lost queries");
  CHECK(c.guided_queries > 10);
  CHECK(c.lost_queries > 0);  // the lost state's sweeps ran too (18 measured)
  CHECK(navigating.relocalisation_corrections() > 0);
  CHECK(navigating.relocalisation_corrections() == c.relocalised);
  CHECK(allocations == 0);
  CHECK(bytes == 0);
}
