// sae-replay: feeds the engine from a replay log (sae-sim --record) and compares every tick's end
// with the log's. Exit 0: every tick matched ("OK N ticks"); 1: the replay diverged (the first
// differing tick, field, both values and the first differing sub-hash); 2: the log cannot be
// replayed (not a log, other schema, a corrupted record, bad arguments or configuration).
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "engine/engine.hpp"
#include "platform/replay/log_reader.hpp"
#include "platform/replay/replay_hal.hpp"
#include "tools/common/exit_codes.hpp"
#include "tools/common/replay_setup.hpp"
#include "tools/common/version.hpp"

namespace {

using namespace sae;

const char* kUsage =
    "usage: sae-replay LOG [--set KEY=VALUE]... [--quiet]\n"
    "  replays a log written by sae-sim --record and compares every tick's end with it\n"
    "  --set KEY=VALUE  changes one engine or sae.* setting against the recorded configuration\n"
    "                   (the replay then shows where that change first alters a decision)\n"
    "  --version        the version and the source tree it was built from\n"
    "Exit status: 0 OK, 1 diverged, 2 the log cannot be replayed (not a file, unreadable,\n"
    "corrupted, cut off before its first tick, bad arguments or configuration).\n";

int cannot(const std::string& message) {
  std::fprintf(stderr, "sae-replay: %s\n", message.c_str());
  return tools::kExitBadInput;
}

std::string hex(std::uint64_t v) {
  char text[32];
  std::snprintf(text, sizeof text, "0x%016" PRIx64, v);
  return text;
}

// Compares each tick as it ends; stops the engine at a divergence or after the log's last tick.
class Comparer final : public engine::TickObserver {
 public:
  Comparer(engine::Engine& engine, replay::ReplayHal& replay, const replay::LogReader& log)
      : engine_(engine), replay_(replay), log_(log) {}
  void after_tick(hal::TimeNs) override {
    if (!replay_.end_tick(engine_.tick_end())) {
      replay_.stop_feeding();
      engine_.stop();
      return;
    }
    if (!log_.complete() && engine_.tick_end().tick >= log_.complete_ticks()) {
      replay_.stop_feeding();
      engine_.stop();
      stopped_at_log_end = true;
    }
  }
  bool stopped_at_log_end = false;

 private:
  engine::Engine& engine_;
  replay::ReplayHal& replay_;
  const replay::LogReader& log_;
};

}  // namespace

int main(int argc, char** argv) {
  std::string path;
  std::vector<std::string> settings;
  bool quiet = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--set" && i + 1 < argc && std::strchr(argv[i + 1], '=')) {
      settings.push_back(argv[++i]);
    } else if (a == "--quiet") {
      quiet = true;
    } else if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return tools::kExitOk;
    } else if (a == "--version") {
      tools::print_version("sae-replay");
      return tools::kExitOk;
    } else if (!a.empty() && a[0] != '-' && path.empty()) {
      path = a;
    } else {
      std::fprintf(stderr, "sae-replay: unexpected argument '%s'\n%s", a.c_str(), kUsage);
      return tools::kExitBadInput;
    }
  }
  if (path.empty()) {
    std::fprintf(stderr, "sae-replay: no log given\n%s", kUsage);
    return tools::kExitBadInput;
  }
  const auto wall_start = std::chrono::steady_clock::now();  // the tool's speed report only

  replay::LogReader log;
  Status s = tools::open_replay_log(path, log);
  if (!s) return cannot(s.message());
  const replay::LogMetadata& meta = log.metadata();
  if (log.unknown_records() > 0)
    std::fprintf(stderr, "sae-replay: %s: skipped %" PRIu64 " records of unknown type\n",
                 path.c_str(), log.unknown_records());
  if (log.truncated())
    std::fprintf(stderr,
                 "sae-replay: %s: cut off at byte %zu in tick %" PRIu64
                 " (an incomplete record): replaying the %" PRIu64 " complete ticks before it\n",
                 path.c_str(), log.truncated_at(), log.truncated_in_tick(), log.complete_ticks());
  if (log.truncated() && log.complete_ticks() == 0)
    return cannot(path + ": cut off at byte " + std::to_string(log.truncated_at()) +
                  " before its first complete tick: nothing to replay");
  if (log.dropped_at_tick() > 0)
    std::fprintf(stderr,
                 "sae-replay: %s: the recorder dropped %" PRIu64 " records in tick %" PRIu64
                 " (its ring was full): replaying the %" PRIu64 " complete ticks before\n",
                 path.c_str(), log.dropped_records(), log.dropped_at_tick(), log.complete_ticks());

  // The configuration and the mission, as recorded, then any --set.
  engine::EngineOptions options;
  tools::ReplayMission mission;
  s = tools::configure_from_log(log, path, settings, options, mission);
  if (!s) return cannot(s.message());

  replay::ReplayHal replay(log);
  engine::Engine engine(replay.hal(), *mission.mission);
  s = engine.configure(options);
  if (!s) return cannot(s.with_context(path + ": engine configuration").message());
  Comparer comparer(engine, replay, log);
  engine.start();
  engine.run(meta.run.duration_s, &comparer);
  if (replay.corruption()) replay.diverge_at_end();
  if (!replay.corruption()) return cannot(replay.corruption().message());

  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (replay.diverged()) {
    const replay::Divergence& d = replay.divergence();
    std::printf("DIVERGED at tick %" PRIu64 ": %s: log %s, replay %s", d.tick, d.field.c_str(),
                hex(d.log_value).c_str(), hex(d.replay_value).c_str());
    if (!d.detail.empty()) std::printf(" (%s)", d.detail.c_str());
    if (!d.sub_hash.empty())
      std::printf("; first differing sub-hash: %s (log %s, replay %s)", d.sub_hash.c_str(),
                  hex(d.sub_hash_log).c_str(), hex(d.sub_hash_replay).c_str());
    else
      std::printf("; every sub-hash agrees at that tick");
    std::printf("\n");
    return tools::kExitFailed;
  }
  const engine::TickEnd& last = engine.tick_end();
  std::printf("OK %" PRIu64 " ticks, output_hash %016" PRIx64 "\n", replay.ticks_compared(),
              last.output_hash);
  if (!quiet) {
    const double robot_s = hal::to_seconds(last.now_ns);
    std::fprintf(stderr,
                 "sae-replay: %s: %.1f s of robot time replayed in %.2f s (%.0fx real time); "
                 "log %.2f MB, recorded by %s on %s (%s)\n",
                 path.c_str(), robot_s, wall_s, wall_s > 0 ? robot_s / wall_s : 0.0,
                 static_cast<double>(log.size_bytes()) / 1e6, meta.build.compiler.c_str(),
                 meta.build.target.c_str(), meta.build.commit.c_str());
  }
  return 0;
}
