#pragma once
// What a replay log recorded about its run, rebuilt for the engine: the configuration (then any
// --set KEY=VALUE on top) and the mission, reserved as recorded. Shared by sae-replay and the
// replay benchmark (tools/bench/bench_replay.cpp); standard library only, so both cross-build.
#include <string>
#include <vector>

#include "engine/engine_options.hpp"
#include "fsm/missions/fe_mission.hpp"
#include "fsm/missions/route_mission.hpp"
#include "fsm/missions/sae_mission.hpp"
#include "hal/support/status.hpp"
#include "platform/replay/log_reader.hpp"

namespace sae::tools {

// The mission of a logged run: one of the three, reserved; `mission` points at it.
struct ReplayMission {
  fsm::RouteMission route;
  fsm::FeMission fe;
  fsm::SaeMission sae;
  fsm::Mission* mission = nullptr;
};

// Reads the whole file into `log` (errors name the path).
Status open_replay_log(const std::string& path, replay::LogReader& log);
// The recorded configuration with `settings` ("KEY=VALUE", any key of the run's registry) applied
// on top, and the recorded mission reserved; errors name the log's record and line, or the setting.
Status configure_from_log(const replay::LogReader& log, const std::string& path,
                          const std::vector<std::string>& settings, engine::EngineOptions& options,
                          ReplayMission& mission);

}  // namespace sae::tools
