// Recording costs the tick nothing on the heap: the recording HAL copies every read into the ring
// reserved at start-up, and draining it to the file between ticks writes through a buffer reserved
// when the file was opened. The global operator new is replaced by a counter in this executable.
#include <catch2/catch.hpp>
#include <filesystem>

#include "engine/allocation_counter.hpp"
#include "engine/engine.hpp"
#include "fsm/missions/route_mission.hpp"
#include "platform/replay/recording_hal.hpp"
#include "platform/sim/sim_backend.hpp"
#include "tests/support.hpp"
#include "tools/common/route.hpp"

using namespace sae;

TEST_CASE("zero heap allocations per recorded tick, ring drains included") {
  REQUIRE(engine::allocation_counting_enabled());
  sim::World world;
  REQUIRE(sim::generate_home(1, sim::HomeGeneratorOptions{}, world));
  sim::SimBackend sim;
  REQUIRE(sim.init(world, sim::SimOptions{}, 5));
  fsm::RouteMission route;
  REQUIRE(route.reserve(fsm::RouteOptions{}));
  const std::vector<Point2> tour = tools::scripted_tour(sim.world(), tools::TourOptions{});
  REQUIRE(route.set_route(tour.data(), tour.size()));
  replay::RecordingHal recording(sim.hal());
  REQUIRE(recording.reserve(replay::RecordingOptions{}));
  engine::Engine engine(recording.hal(), route);
  engine.add_external_reservation("recording ring", recording.ring().capacity_bytes());
  REQUIRE(engine.configure(engine::EngineOptions{}));
  // The ring is listed in the engine's budget.
  CHECK(engine.budget().total_bytes() >= recording.ring().capacity_bytes());
  replay::LogMetadata metadata;
  metadata.mission.strategy = "route";
  const std::string path = test::temporary_dir("alloc-recording") + "/run.log";
  REQUIRE(recording.open(path, metadata));
  engine.start();
  const auto step = [&] {
    engine.tick();
    REQUIRE(recording.end_tick(engine.tick_end()));
    sim.advance_to(sim.now_ns() + hal::from_seconds(0.1));
  };
  for (int i = 0; i < 50; ++i) step();  // warm-up: calibration, first plan, first snapshots
  engine::AllocationScope scope;
  for (int i = 0; i < 2000; ++i) step();  // driving, keyframes with stereo pairs, snapshots
  const std::uint64_t allocations = scope.allocations();
  CHECK(engine.keyframes().size() > 30);
  CHECK(recording.ring().dropped_records() == 0);
  CHECK(allocations == 0);
  REQUIRE(recording.close());
  CHECK(std::filesystem::file_size(path) == recording.bytes_written());
}
