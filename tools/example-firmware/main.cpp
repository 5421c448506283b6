// A minimal firmware main on the installed sae package: the QCS605 backend from a board file,
// frontier exploration for a while, the base stopped at the end. It includes only the engine's
// public API (engine/sae_engine.hpp) and the backend's headers; the algorithm and mission headers
// are not part of the package. tools/sae-run is the full program (settings, signals, outputs);
// this shows the few calls a firmware needs.
#include <cstdio>
#include <memory>

#include "engine/sae_engine.hpp"
#include "platform/qcs605/backend.hpp"
#include "platform/qcs605/board.hpp"

int main(int argc, char** argv) {
  using namespace sae;
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: example-firmware BOARD_FILE [ENGINE_CONFIG_FILE]\n");
    return 2;
  }
  qcs605::BoardConfig board;
  Status s = qcs605::load_board_file(argv[1], board);
  if (!s) {
    std::fprintf(stderr, "%s\n", s.message().c_str());
    return 1;
  }
  engine::EngineSettings settings;  // the defaults, then the configuration file if given
  if (argc == 3) s = settings.apply_file(argv[2]);
  if (!s) {
    std::fprintf(stderr, "%s\n", s.message().c_str());
    return 1;
  }
  qcs605::LinuxKernel kernel(board.sysfs_root);
  qcs605::Qcs605Backend backend(kernel);
  s = backend.open(board);  // refuses with every missing device named
  if (!s) {
    std::fprintf(stderr, "%s\n", s.message().c_str());
    return 1;
  }
  // Every capacity is reserved here, before the first tick.
  engine::MissionChoice mission;
  mission.strategy = engine::Exploration::frontier;
  mission.footprint_radius_m = board.base.limits.footprint_radius_m;
  mission.time_limit_s = 600.0;
  std::unique_ptr<engine::SaeEngine> engine;
  s = engine::SaeEngine::create(backend.hal(), settings, mission, engine);
  if (!s) {
    std::fprintf(stderr, "%s\n", s.message().c_str());
    return 1;
  }
  qcs605::RealtimeReport realtime;
  s = qcs605::apply_realtime(kernel, board.realtime, realtime);
  std::fputs(realtime.text().c_str(), stderr);
  if (!s) return 1;
  engine->start();
  engine->run(mission.time_limit_s);  // one tick per period on the backend's monotonic clock
  backend.close();                    // zero command to the base
  const engine::EngineReport report = engine->report();
  std::printf("%s: explored %.1f m, %zu keyframes, %llu ticks\n", report.termination,
              report.distance_m, report.keyframes,
              static_cast<unsigned long long>(engine->statistics().ticks()));
  return 0;
}
