#pragma once
// The settings of a run, shared by every tool that runs the engine (sae-sim, sae-run): a
// configuration file of `key = value` lines, then each --set KEY=VALUE in order, into one registry
// of the engine's and the mission's keys (engine/run_settings.hpp).
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/engine_options.hpp"
#include "fsm/missions/fe_mission.hpp"
#include "fsm/missions/mission_options.hpp"
#include "fsm/missions/sae_mission.hpp"
#include "hal/support/status.hpp"

namespace sae::tools {

// A tool's own keys beside the run's (sae-sim: the simulator's sim.faults.*), declared into the
// same registry, so that --set, --config and --list-settings treat them alike.
struct ToolSettings {
  std::function<void(SettingsScope root)> declare;  // binds the tool's options
  std::function<Status()> validate;
};

// `config_path` may be empty (no file). Errors name the file and line, or the --set argument.
Status apply_run_settings(const std::string& config_path, const std::vector<std::string>& settings,
                          engine::EngineOptions& engine, fsm::MissionOptions& mission,
                          const ToolSettings& tool = {});
// Every key with its current value, one per line (--list-settings): a configuration file that
// --config reads back to the same options.
std::string run_setting_keys(const engine::EngineOptions& engine,
                             const fsm::MissionOptions& mission, const ToolSettings& tool = {});

// The settings step of a tool's main: apply_run_settings (a refusal printed as "tool: message" on
// stderr: kExitBadInput), then with `list_settings` every key on stdout (run_setting_keys:
// kExitOk). The exit status main returns then; none when the run goes on.
std::optional<int> settle_run_settings(const char* tool, const std::string& config_path,
                                       const std::vector<std::string>& settings, bool list_settings,
                                       engine::EngineOptions& engine, fsm::MissionOptions& mission,
                                       const ToolSettings& tool_settings = {});

// The exploration mission of a run, "sae" or "fe" (any other strategy is refused), reserved for
// snapshots of the engine's map with the base's footprint; time_limit_s, the run's, caps FE's
// exploration and SAE's discovery. `mission` points at the one reserved.
Status reserve_exploration_mission(const std::string& strategy, const algos::OccupancyOptions& map,
                                   const fsm::MissionOptions& options, double footprint_radius_m,
                                   double time_limit_s, fsm::SaeMission& sae, fsm::FeMission& fe,
                                   fsm::Mission*& mission);

}  // namespace sae::tools
