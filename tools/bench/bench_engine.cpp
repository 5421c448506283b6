// Engine tick cost on a 280 m2 generated home at 5 cm: the whole tick (HAL reads, dead reckoning,
// scan extraction, occupancy update, keyframes, snapshot, mission, motion planner), its work units,
// allocations in the tick loop, and peak memory. Prints figures; asserts nothing.
#include <cinttypes>
#include <cstdio>

#include "engine/allocation_counter.hpp"
#include "engine/engine.hpp"
#include "fsm/route_mission.hpp"
#include "platform/sim/sim_backend.hpp"
#include "platform/sim/world.hpp"
#include "tools/bench/support.hpp"
#include "tools/common/route.hpp"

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

int main(int argc, char** argv) {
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
              bench::peak_memory_bytes());
  return 0;
}
