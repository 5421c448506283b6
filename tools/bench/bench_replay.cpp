// The engine's tick cost fed from a replay log (sae-sim --record; the golden logs in tests/golden),
// with no simulator: it builds in the engine-side build (SAE_ENGINE_ONLY), so the same figures can
// be taken on the target or under qemu-aarch64. Prints, per stage of the tick, thread CPU ms and
// work units (median, p99, max), the HAL read time apart, allocations per tick after warm-up and
// peak memory; asserts nothing (the exit code says only whether the log could be replayed and
// whether the replay matched it).
//   bench_replay LOG [--warm-up-s S]
// Under an emulator the times are the emulation's, not the device's: only the work units and the
// allocation count carry over.
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "engine/allocation_counter.hpp"
#include "engine/engine.hpp"
#include "platform/replay/log_reader.hpp"
#include "platform/replay/replay_hal.hpp"
#include "tools/bench/support.hpp"
#include "tools/common/process_memory.hpp"
#include "tools/common/replay_setup.hpp"

namespace {

using namespace sae;

// Feeds the replay tick by tick and counts the allocations of each tick after warm-up: the
// counter is read at the end of every tick, so each count covers one whole iteration of run()
// (the sleep to the next deadline and the tick).
class Observer final : public engine::TickObserver {
 public:
  Observer(engine::Engine& engine, replay::ReplayHal& replay, const replay::LogReader& log,
           hal::TimeNs warm_up_ns)
      : engine_(engine), replay_(replay), log_(log), warm_up_ns_(warm_up_ns) {}
  void after_tick(hal::TimeNs now_ns) override {
    const std::uint64_t count = engine::allocation_counts().allocations;
    if (start_ns_ < 0) start_ns_ = now_ns;
    if (now_ns - start_ns_ > warm_up_ns_) tick_allocations += count - last_count_;
    if (!replay_.end_tick(engine_.tick_end()) ||
        (!log_.complete() && engine_.tick_end().tick >= log_.complete_ticks())) {
      replay_.stop_feeding();
      engine_.stop();
    }
    last_count_ = engine::allocation_counts().allocations;
  }
  std::uint64_t tick_allocations = 0;

 private:
  engine::Engine& engine_;
  replay::ReplayHal& replay_;
  const replay::LogReader& log_;
  hal::TimeNs warm_up_ns_;
  hal::TimeNs start_ns_ = -1;
  std::uint64_t last_count_ = 0;
};

int fail(const std::string& message) {
  std::fprintf(stderr, "bench_replay: %s\n", message.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string path;
  double warm_up_s = 5.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--warm-up-s" && i + 1 < argc) {
      warm_up_s = std::atof(argv[++i]);
    } else if (!a.empty() && a[0] != '-' && path.empty()) {
      path = a;
    } else {
      return fail("usage: bench_replay LOG [--warm-up-s S] (unexpected '" + a + "')");
    }
  }
  if (path.empty()) return fail("usage: bench_replay LOG [--warm-up-s S]");
  if (!engine::allocation_counting_enabled()) return fail("built without the counting allocator");

  replay::LogReader log;
  Status s = tools::open_replay_log(path, log);
  if (!s) return fail(s.message());
  engine::EngineOptions options;
  tools::ReplayMission mission;
  s = tools::configure_from_log(log, path, {}, options, mission);
  if (!s) return fail(s.message());
  replay::ReplayHal replay(log);
  engine::Engine engine(replay.hal(), *mission.mission);
  s = engine.configure(options);
  if (!s) return fail(s.with_context(path + ": engine configuration").message());

  const replay::LogMetadata& meta = log.metadata();
  std::printf("log %s: mission %s, %.0f s recorded by %s on %s\n", path.c_str(),
              meta.mission.strategy.c_str(), meta.run.duration_s, meta.build.compiler.c_str(),
              meta.build.target.c_str());
  Observer observer(engine, replay, log, hal::from_seconds(warm_up_s));
  engine.start();
  engine.run(meta.run.duration_s, &observer);
  if (replay.corruption()) replay.diverge_at_end();
  if (!replay.corruption()) return fail(replay.corruption().message());

  const engine::TickStatistics& st = engine.statistics();
  bench::print_tick_statistics(st, "HAL reads (replay: log decoding)");
  std::printf("ticks %" PRIu64 ", overruns %" PRIu64 ", replay %s (%" PRIu64 " ticks compared)\n",
              st.ticks(), st.overruns(), replay.diverged() ? "DIVERGED" : "matched the log",
              replay.ticks_compared());
  std::printf("allocations in ticks after %.0f s of warm-up: %" PRIu64 "\n", warm_up_s,
              observer.tick_allocations);
  std::printf("reserved %zu bytes of a %zu byte budget; peak memory %" PRIu64 " bytes\n",
              engine.budget().total_bytes(), engine.budget().budget_bytes(),
              tools::peak_memory_bytes());
  return replay.diverged() ? 1 : 0;
}
