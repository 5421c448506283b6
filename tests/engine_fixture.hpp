#pragma once
// A simulated robot with an engine and a scripted route, shared by the engine tests.
#include <memory>
#include <vector>

#include "engine/engine.hpp"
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

  // A generated home, a scripted tour through it, the engine configured with `options`, the
  // simulator injecting `faults`.
  Status build(std::uint64_t world_seed, std::uint64_t run_seed, double drift,
               const engine::EngineOptions& options = engine::EngineOptions{},
               const sim::FaultOptions& faults = sim::FaultOptions{}) {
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
    return engine->configure(options);
  }
};

}  // namespace sae::test
