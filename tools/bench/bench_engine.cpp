// Engine tick cost, two modes; both print figures and assert nothing.
//   bench_engine [DURATION_S]: a scripted route on a 280 m2 generated home at 5 cm: the whole tick
//     (HAL reads, dead reckoning, scan extraction, occupancy update, keyframes, snapshot, mission,
//     motion planner), its work units, allocations in the tick loop, and peak memory.
//   bench_engine mission [--strategy sae|fe] [--world FILE | --generate N | --large] [--seed N]
//     [--drift X] [--duration-s S] [--save-map FILE] [--load-map FILE]: a whole exploration
//     mission (default: SAE on the default world, generated home 1, at drift 1; --load-map: the
//     mission run in a saved map, relocalising against it): per stage of the tick, thread CPU ms
//     and work units (median, p99, max), the time inside HAL reads apart, allocations per tick
//     after warm-up, and memory: the engine's reservation against its budget, the engine's own
//     heap, and the process peak taken apart (runtime and libraries, simulator, engine).
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "algos/map_file/loaded_map.hpp"
#include "algos/map_file/saved_map.hpp"
#include "engine/allocation_counter.hpp"
#include "engine/engine.hpp"
#include "engine/loaded_map_capacities.hpp"
#include "fsm/missions/fe_mission.hpp"
#include "fsm/missions/route_mission.hpp"
#include "fsm/missions/sae_mission.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/world.hpp"
#include "tools/bench/support.hpp"
#include "tools/common/process_memory.hpp"
#include "tools/common/route.hpp"
#include "tools/common/settings.hpp"

namespace {
// Passes the simulated camera through and measures its read(), where the simulator renders.
class TimedCamera final : public sae::hal::StereoCamera {
 public:
  explicit TimedCamera(sae::hal::StereoCamera& camera) : camera_(camera) {}
  sae::hal::StereoCameraInfo info() const override { return camera_.info(); }
  sae::hal::ReadResult read(sae::hal::StereoFrame& frame) override {
    const double start = sae::bench::thread_cpu_time_ms();
    const sae::hal::ReadResult result = camera_.read(frame);
    render_ms += sae::bench::thread_cpu_time_ms() - start;
    return result;
  }
  double render_ms = 0.0;

 private:
  sae::hal::StereoCamera& camera_;
};
}  // namespace

using namespace sae;

namespace {

int run_mission(int argc, char** argv) {
  // Before anything of the run exists: the C++ runtime and the shared libraries (OpenCV, linked
  // for the simulator's renderer).
  const std::uint64_t resident_at_start = tools::resident_memory_bytes();
  std::string strategy = "sae", world_path, save_map_path, load_map_path;
  std::uint64_t generate = 1, seed = 1;
  bool large = false;
  double drift = 1.0, duration_s = 7200.0;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--strategy" && has_value)
      strategy = argv[++i];
    else if (a == "--world" && has_value)
      world_path = argv[++i];
    else if (a == "--generate" && has_value)
      generate = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--large")
      large = true;
    else if (a == "--seed" && has_value)
      seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--drift" && has_value)
      drift = std::atof(argv[++i]);
    else if (a == "--duration-s" && has_value)
      duration_s = std::atof(argv[++i]);
    else if (a == "--save-map" && has_value)
      save_map_path = argv[++i];
    else if (a == "--load-map" && has_value)
      load_map_path = argv[++i];
    else {
      std::fprintf(stderr, "bench_engine mission: unknown or incomplete argument '%s'\n",
                   a.c_str());
      return 2;
    }
  }
  if (strategy != "sae" && strategy != "fe") {
    std::fprintf(stderr, "bench_engine mission: --strategy must be sae or fe\n");
    return 2;
  }
  sim::World world;
  Status s;
  if (!world_path.empty()) {
    s = sim::load_world(world_path, world);
  } else if (large) {
    sim::HomeGeneratorOptions home;  // the route mode's home: 250-280 m2
    home.min_area_m2 = 250.0;
    home.max_area_m2 = 280.0;
    s = sim::generate_home(11, home, world);
  } else {
    s = sim::generate_home(generate, sim::HomeGeneratorOptions{}, world);
  }
  if (!s) {
    std::fprintf(stderr, "bench_engine: world: %s\n", s.message().c_str());
    return 1;
  }
  sim::SimOptions sim_options;
  sim_options.drift_scale = drift;
  sim::SimBackend sim;
  if (s = sim.init(world, sim_options, seed); !s) {
    std::fprintf(stderr, "bench_engine: %s\n", s.message().c_str());
    return 1;
  }
  const std::uint64_t resident_with_simulator = tools::resident_memory_bytes();
  const engine::EngineOptions options;
  fsm::SaeMission sae;
  fsm::FeMission fe;
  fsm::Mission* mission = nullptr;
  // The engine's own memory, counted by the counting operator new: what the missions, the engine's
  // configuration and its ticks allocate (frees are not subtracted, so it bounds what the engine
  // holds from above), plus the objects themselves. The simulator, the world and the C++ runtime
  // are in peak memory (process RSS) only.
  std::uint64_t engine_heap_bytes = 0;
  const engine::AllocationScope mission_scope;
  const fsm::MissionOptions mission_options;
  if (s = tools::reserve_exploration_mission(strategy, options.map, mission_options,
                                             sim_options.robot.footprint_radius_m, duration_s, sae,
                                             fe, mission);
      !s) {
    std::fprintf(stderr, "bench_engine: %s\n", s.message().c_str());
    return 1;
  }
  engine::Engine engine(sim.hal(), *mission);
  algos::map_file::LoadedMap saved_map;
  if (!load_map_path.empty()) {
    // As sae-sim does: the map reserves what the file holds and is read from the file a piece at
    // a time, so the window it is read through is counted in the engine's memory.
    algos::map_file::LoadedMapCapacities capacities;
    if (s = algos::map_file::fitted_capacities(engine::loaded_map_capacities(options),
                                               load_map_path, capacities);
        s)
      s = saved_map.reserve(capacities);
    if (s) s = algos::map_file::load_map(load_map_path, saved_map);
    if (!s) {
      std::fprintf(stderr, "bench_engine: --load-map: %s\n", s.message().c_str());
      return 1;
    }
    engine.set_saved_map(&saved_map);
  }
  if (s = engine.configure(options); !s) {
    std::fprintf(stderr, "bench_engine: %s\n", s.message().c_str());
    return 1;
  }
  engine_heap_bytes += mission_scope.bytes();
  std::printf("mission %s%s, world %s (%.0f m2 free), seed %llu, drift %.2f\n", strategy.c_str(),
              load_map_path.empty() ? "" : " in a saved map",
              !world_path.empty() ? world_path.c_str()
              : large             ? "generated:11 (250-280 m2)"
                                  : ("generated:" + std::to_string(generate)).c_str(),
              sim.world().free_area_m2(), static_cast<unsigned long long>(seed), drift);
  // The engine's run() loop, with allocations counted inside each tick only (the simulator's own
  // stepping between ticks is not the engine's).
  std::uint64_t tick_allocations = 0;
  engine.start();
  const hal::TimeNs period = hal::from_seconds(1.0 / options.control_rate_hz);
  for (hal::TimeNs t = 0; t <= hal::from_seconds(duration_s); t += period) {
    const engine::AllocationScope scope;
    engine.tick();
    engine_heap_bytes += scope.bytes();
    if (t > hal::from_seconds(5.0)) tick_allocations += scope.allocations();
    if (engine.state() == engine::EngineState::finished) break;
    sim.advance_to(t + period);
  }
  const engine::TickStatistics& st = engine.statistics();
  bench::print_tick_statistics(st, "HAL reads (simulator: ray casts, render)");
  std::printf(
      "ticks %llu, overruns %llu, mission %s (%s), %.0f s simulated\n",
      static_cast<unsigned long long>(st.ticks()), static_cast<unsigned long long>(st.overruns()),
      engine.mission().state() == fsm::MissionState::succeeded ? "succeeded" : "not succeeded",
      engine.mission().termination(), hal::to_seconds(sim.now_ns()));
  std::printf("allocations in ticks after warm-up: %llu\n",
              static_cast<unsigned long long>(tick_allocations));
  const algos::VisualCounters& visual = engine.visual().counters();
  std::printf(
      "keyframes %zu of %zu; feature store %zu of %zu slots (store_full %llu, culled %llu); "
      "keyframes_refused_capacity %llu; graph edges %zu\n",
      engine.keyframes().size(), engine.keyframes().capacity(), engine.visual().store().size(),
      engine.visual().store().capacity(), static_cast<unsigned long long>(visual.store_full),
      static_cast<unsigned long long>(visual.culled),
      static_cast<unsigned long long>(engine.counters().keyframes_refused_capacity),
      engine.slam().graph().edge_count());
  const std::uint64_t engine_bytes = engine_heap_bytes + sizeof(engine::Engine) +
                                     sizeof(fsm::SaeMission) + sizeof(fsm::FeMission) +
                                     sizeof(algos::map_file::LoadedMap);
  const std::uint64_t peak = tools::peak_memory_bytes();
  const auto mb = [](std::uint64_t bytes) { return static_cast<double>(bytes) / 1e6; };
  std::printf("engine reserved %.2f MB (%.2f MiB) of a %.2f MB (%.0f MiB) budget\n",
              mb(engine.budget().total_bytes()),
              static_cast<double>(engine.budget().total_bytes()) / 1048576.0,
              mb(engine.budget().budget_bytes()),
              static_cast<double>(engine.budget().budget_bytes()) / 1048576.0);
  std::printf(
      "engine memory %.2f MB (%.2f MiB): heap allocated by the missions, the engine's "
      "configuration, the saved map and the ticks (frees not subtracted) plus the objects\n",
      mb(engine_bytes), static_cast<double>(engine_bytes) / 1048576.0);
  const std::uint64_t simulator_bytes =
      resident_with_simulator > resident_at_start ? resident_with_simulator - resident_at_start : 0;
  const std::uint64_t others = resident_at_start + simulator_bytes;
  // The counted heap never subtracts frees, so the process peak less what was resident before
  // the engine existed bounds the engine's resident peak more tightly.
  std::printf(
      "process peak %.2f MB = runtime and libraries %.2f + simulator (world, renderer, ray "
      "caster) %.2f + the engine and the tool's run-time buffers at most %.2f (%.2f MiB)\n",
      mb(peak), mb(resident_at_start), mb(simulator_bytes), peak > others ? mb(peak - others) : 0.0,
      peak > others ? static_cast<double>(peak - others) / 1048576.0 : 0.0);
  if (!save_map_path.empty()) {
    algos::map_file::SavedMapView view;
    view.grid = &engine.map();
    view.keyframes = &engine.keyframes();
    view.graph = &engine.slam().graph();
    view.features = &engine.visual().store();
    if (s = algos::map_file::save_map(view, save_map_path); !s) {
      std::fprintf(stderr, "bench_engine: --save-map: %s\n", s.message().c_str());
      return 1;
    }
  }
  std::printf("%s", engine.budget().table().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "mission") return run_mission(argc, argv);
  const double duration_s = argc > 1 ? std::atof(argv[1]) : 600.0;
  sim::HomeGeneratorOptions home;
  home.min_area_m2 = 250.0;
  home.max_area_m2 = 280.0;
  sim::World world;
  if (Status s = sim::generate_home(11, home, world); !s) {
    std::fprintf(stderr, "bench_engine: %s\n", s.message().c_str());
    return 1;
  }
  sim::SimBackend sim;
  if (Status s = sim.init(world, sim::SimOptions{}, 1); !s) {
    std::fprintf(stderr, "bench_engine: %s\n", s.message().c_str());
    return 1;
  }
  fsm::RouteMission route;
  route.reserve(fsm::RouteOptions{});
  const auto tour = tools::scripted_tour(sim.world(), tools::TourOptions{});
  route.set_route(tour.data(), tour.size());
  const hal::Hal devices = sim.hal();
  TimedCamera camera(devices.stereo);
  engine::Engine engine(hal::Hal{devices.clock, devices.depth, devices.imu, devices.drive, camera},
                        route);
  if (Status s = engine.configure(engine::EngineOptions{}); !s) {
    std::fprintf(stderr, "bench_engine: %s\n", s.message().c_str());
    return 1;
  }
  std::printf("world: generated home, %.0f m2 free, %d x %d cells at %.2f m\n",
              sim.world().free_area_m2(), sim.world().width, sim.world().height,
              sim.world().resolution_m);
  std::printf("%s", engine.budget().table().c_str());

  std::vector<double> tick_ms, tick_cpu_ms, keyframe_cpu_ms, plain_cpu_ms;
  tick_ms.reserve(static_cast<std::size_t>(duration_s * 10) + 10);
  tick_cpu_ms.reserve(static_cast<std::size_t>(duration_s * 10) + 10);
  engine.start();
  const hal::TimeNs period = hal::from_seconds(0.1);
  std::uint64_t tick_allocations = 0;
  for (hal::TimeNs t = 0; t <= hal::from_seconds(duration_s); t += period) {
    const double start = bench::host_time_ms();
    const double cpu_start = bench::thread_cpu_time_ms();
    engine::AllocationScope scope;
    const std::size_t keyframes_before = engine.keyframes().size();
    camera.render_ms = 0.0;
    engine.tick();
    const std::uint64_t allocations = scope.allocations();
    const double cpu_ms = bench::thread_cpu_time_ms() - cpu_start;
    tick_cpu_ms.push_back(cpu_ms);
    // The simulated camera renders inside read(); a real driver hands over a buffer.
    (engine.keyframes().size() > keyframes_before ? keyframe_cpu_ms : plain_cpu_ms)
        .push_back(cpu_ms - camera.render_ms);
    tick_ms.push_back(bench::host_time_ms() - start);
    if (t > hal::from_seconds(5.0)) tick_allocations += allocations;
    sim.advance_to(t + period);
    if (engine.state() == engine::EngineState::finished) break;
  }
  bench::print_row("engine tick (thread CPU)", bench::summarize(tick_cpu_ms), "ms");
  bench::print_row("engine tick (wall clock)", bench::summarize(tick_ms), "ms");
  bench::print_row("ticks without a keyframe (thread CPU)", bench::summarize(plain_cpu_ms), "ms");
  bench::print_row("keyframe ticks minus camera render", bench::summarize(keyframe_cpu_ms), "ms");
  const auto work = engine.statistics().work_units();
  std::printf("%-44s n=%-6llu median=%-10.4g p99=%-10.4g max=%-10.4g work units\n",
              "engine tick (work)", static_cast<unsigned long long>(work.count), work.median,
              work.p99, work.max);
  std::printf(
      "distance %.1f m, keyframes %zu, mission %s (%s)\n", sim.distance_travelled_m(),
      engine.keyframes().size(),
      engine.mission().state() == fsm::MissionState::succeeded ? "succeeded" : "not finished",
      engine.mission().termination());
  std::printf("allocations in ticks after warm-up: %" PRIu64 "\n", tick_allocations);
  std::printf("reserved %zu bytes of a %zu byte budget; peak memory %" PRIu64 " bytes\n",
              engine.budget().total_bytes(), engine.budget().budget_bytes(),
              tools::peak_memory_bytes());
  return 0;
}
