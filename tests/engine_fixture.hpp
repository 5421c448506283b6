#pragma once
// A simulated robot with an engine and a scripted route, shared by the engine tests: built in
// one call, stepped a tick at a time, its map saved and loaded as navigation loads it.
#include <memory>
#include <string>
#include <vector>

#include "algos/map_file/loaded_map.hpp"
#include "algos/map_file/saved_map.hpp"
#include "engine/engine.hpp"
#include "engine/loaded_map_capacities.hpp"
#include "fsm/missions/route_mission.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/world.hpp"
#include "tools/common/route.hpp"

namespace sae::test {

struct SimulatedRobot {
  sim::World world;
  sim::SimBackend sim;
  fsm::RouteMission route;
  std::unique_ptr<engine::Engine> engine;
  std::vector<Point2> tour;

  // A generated home, a scripted tour through it, the engine configured with `options` (on
  // `saved_map`, as navigation starts, when there is one), the simulator injecting `faults`.
  Status build(std::uint64_t world_seed, std::uint64_t run_seed, double drift,
               const engine::EngineOptions& options = engine::EngineOptions{},
               const sim::FaultOptions& faults = sim::FaultOptions{},
               const algos::map_file::LoadedMap* saved_map = nullptr) {
    Status s = sim::generate_home(world_seed, sim::HomeGeneratorOptions{}, world);
    if (!s) return s;
    sim::SimOptions sim_options;
    sim_options.drift_scale = drift;
    sim_options.faults = faults;
    s = sim.init(world, sim_options, run_seed);
    if (!s) return s;
    s = route.reserve(fsm::RouteOptions{});
    if (!s) return s;
    tour = tools::scripted_tour(sim.world(), tools::TourOptions{});
    s = route.set_route(tour.data(), tour.size());
    if (!s) return s;
    engine = std::make_unique<engine::Engine>(sim.hal(), route);
    if (saved_map != nullptr) engine->set_saved_map(saved_map);
    return engine->configure(options);
  }

  // One tick of `driven` (an engine on this robot's hal), then the simulated clock 0.1 s on.
  void step(engine::Engine& driven) {
    driven.tick();
    sim.advance_to(sim.now_ns() + hal::from_seconds(0.1));
  }
  // `ticks` ticks of the robot's own engine.
  void step(int ticks = 1) {
    for (int i = 0; i < ticks; ++i) step(*engine);
  }

  // The engine's map as a saved map holds it: grid, keyframes, pose graph and feature store.
  algos::map_file::SavedMapView map_view() const {
    return {&engine->map(), &engine->keyframes(), &engine->slam().graph(),
            &engine->visual().store()};
  }
};

// Reserves `map` for what an engine configured with `options` saves, and loads `path` into it.
inline Status load_engine_map(const std::string& path, const engine::EngineOptions& options,
                              algos::map_file::LoadedMap& map) {
  const Status reserved = map.reserve(engine::loaded_map_capacities(options));
  if (!reserved) return reserved;
  return algos::map_file::load_map(path, map);
}

}  // namespace sae::test
