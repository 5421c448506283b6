// A minimal firmware main on the installed sae package: the QCS605 backend from a board file,
// frontier exploration for a while, the base stopped at the end. tools/sae-run is the full
// program (settings, signals, outputs); this shows the few calls a firmware needs.
#include <cstdio>

#include "engine/engine.hpp"
#include "fsm/fe_mission.hpp"
#include "platform/qcs605/backend.hpp"
#include "platform/qcs605/board.hpp"

int main(int argc, char** argv) {
  using namespace sae;
  if (argc != 2) {
    std::fprintf(stderr, "usage: example-firmware BOARD_FILE\n");
    return 2;
  }
  qcs605::BoardConfig board;
  Status s = qcs605::load_board_file(argv[1], board);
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
  engine::EngineOptions options;
  algos::OccupancyGrid geometry;
  fsm::FeMissionOptions mission_options;
  mission_options.explorer.costmap.footprint_radius_m = board.base.limits.footprint_radius_m;
  fsm::FeMission mission;
  s = geometry.reserve(options.map);
  if (s) s = mission.reserve(mission_options, geometry);
  engine::Engine engine(backend.hal(), mission);
  if (s) s = engine.configure(options);
  if (!s) {
    std::fprintf(stderr, "%s\n", s.message().c_str());
    return 1;
  }
  qcs605::RealtimeReport realtime;
  s = qcs605::apply_realtime(kernel, board.realtime, realtime);
  std::fputs(realtime.text().c_str(), stderr);
  if (!s) return 1;
  engine.start();
  engine.run(600.0);  // one tick per period on the backend's monotonic clock
  backend.close();    // zero command to the base
  std::printf("explored %.1f m, %zu keyframes\n", engine.distance_m(), engine.keyframes().size());
  return 0;
}
