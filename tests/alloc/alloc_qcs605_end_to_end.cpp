// The engine's tick on the QCS605 backend (V4L2, IIO and serial drivers reading the simulator
// through the fake devices) allocates nothing after warm-up. Only the tick is counted: the fake
// devices and the simulator behind them are the test's, not the product's.
#include <catch2/catch.hpp>
#include <memory>

#include "engine/allocation_counter.hpp"
#include "engine/engine.hpp"
#include "engine/sae_engine.hpp"
#include "fsm/missions/fe_mission.hpp"
#include "platform/qcs605/backend.hpp"
#include "platform/replay/recording_hal.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/world.hpp"
#include "tests/qcs605/simulated_board.hpp"
#include "tests/support.hpp"
#include "tools/sae-run/device_log.hpp"

using namespace sae;

namespace {
// Generated home 1 in the simulator behind the fake devices, and the QCS605 backend reading them
// (with the counting operator new linked: the tests count allocations).
struct BoardRig {
  sim::World world;
  sim::SimBackend sim;
  std::unique_ptr<test::SimulatedBoard> simulated;
  std::unique_ptr<qcs605::Qcs605Backend> backend;
  BoardRig() {
    REQUIRE(engine::allocation_counting_enabled());
    REQUIRE(sim::generate_home(1, sim::HomeGeneratorOptions{}, world));
    REQUIRE(sim.init(world, sim::SimOptions{}, 3));
    simulated = std::make_unique<test::SimulatedBoard>(sim);
    backend = std::make_unique<qcs605::Qcs605Backend>(simulated->kernel);
    REQUIRE(backend->open(simulated->board));
  }
};
// The same with an FE mission for the engine's default map and the board's footprint.
struct FeBoardRig : BoardRig {
  engine::EngineOptions options;
  algos::OccupancyGrid geometry;
  fsm::FeMission mission;
  FeBoardRig() {
    REQUIRE(geometry.reserve(options.map));
    fsm::ExplorationOptions exploration;
    exploration.explorer.costmap.footprint_radius_m =
        simulated->board.base.limits.footprint_radius_m;
    REQUIRE(mission.reserve(exploration, fsm::FeMissionOptions{}, geometry));
  }
};
// Runs up to `ticks` ticks 0.1 s apart on the backend's clock and returns the heap allocations
// counted inside the ticks after the first 50 (calibration and the first plans). `tick` runs one
// tick and returns false to stop after it.
template <typename Tick>
std::uint64_t allocations_after_warm_up(hal::Clock& clock, int ticks, Tick tick) {
  std::uint64_t allocations = 0;
  for (int i = 0; i < ticks; ++i) {
    engine::AllocationScope scope;
    const bool go_on = tick();
    if (i >= 50) allocations += scope.allocations();
    if (!go_on) break;
    clock.sleep_until_ns(clock.now_ns() + hal::from_seconds(0.1));
  }
  return allocations;
}
}  // namespace

TEST_CASE_METHOD(FeBoardRig, "zero heap allocations per tick on the QCS605 backend") {
  engine::Engine engine(backend->hal(), mission);
  REQUIRE(engine.configure(options));
  engine.start();
  const std::uint64_t allocations = allocations_after_warm_up(backend->clock(), 650, [&] {
    engine.tick();
    return true;
  });
  CHECK(sim.distance_travelled_m() > 3.0);
  CHECK(engine.keyframes().size() > 5);
  CHECK(engine.counters().depth_frames > 500);
  CHECK(allocations == 0);
}

TEST_CASE_METHOD(BoardRig,
                 "the public API (sae_engine.hpp) on the QCS605 backend: zero heap allocations "
                 "per tick") {
  // What a firmware main does (tools/example-firmware): settings, create (the start-up), ticks.
  engine::EngineSettings settings;
  REQUIRE(settings.apply("engine.control_rate_hz", "10", "test"));
  engine::MissionChoice choice;
  choice.strategy = engine::Exploration::sae;
  choice.footprint_radius_m = simulated->board.base.limits.footprint_radius_m;
  choice.time_limit_s = 120.0;
  std::unique_ptr<engine::SaeEngine> engine;
  REQUIRE(engine::SaeEngine::create(backend->hal(), settings, choice, engine));
  REQUIRE(engine->reserved_bytes() <= engine->budget_bytes());
  engine->start();
  const std::uint64_t allocations = allocations_after_warm_up(backend->clock(), 400, [&] {
    engine->tick();
    return !engine->report().mission_ended;
  });
  const engine::EngineReport report = engine->report();
  CHECK(report.state == engine::EngineState::running);
  CHECK(report.distance_m > 1.0);
  CHECK(engine->statistics().ticks() == 400);
  CHECK(engine->counters().depth_frames > 300);
  CHECK(allocations == 0);
}

TEST_CASE_METHOD(FeBoardRig,
                 "zero heap allocations per tick on the QCS605 backend while sae-run records") {
  replay::RecordingHal recording(backend->hal());
  REQUIRE(recording.reserve(tools::device_recording_options(simulated->board)));
  engine::Engine engine(recording.hal(), mission);
  REQUIRE(engine.configure(options));
  REQUIRE(recording.open(
      test::temporary_dir("alloc-qcs605-recording") + "/run.log",
      tools::device_log_metadata(options, "fe", fsm::MissionOptions{}, simulated->board, 65.0)));
  engine.start();
  const std::uint64_t allocations = allocations_after_warm_up(backend->clock(), 650, [&] {
    engine.tick();
    REQUIRE(recording.end_tick(engine.tick_end()));  // the ring drained to the file
    return true;
  });
  CHECK(engine.keyframes().size() > 5);
  CHECK(recording.ring().dropped_records() == 0);
  CHECK(allocations == 0);
  REQUIRE(recording.close());
}
