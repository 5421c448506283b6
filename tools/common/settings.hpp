#pragma once
// The settings of a run, shared by every tool that runs the engine (sae-sim, sae-run): a
// configuration file of `key = value` lines, then each --set KEY=VALUE in order; keys starting
// with "sae." set the SAE mission, every other key the engine.
#include <string>
#include <vector>

#include "engine/engine_options.hpp"
#include "fsm/fe_mission.hpp"
#include "fsm/sae_mission.hpp"
#include "fsm/sae_options.hpp"
#include "hal/core/status.hpp"

namespace sae::tools {

// `config_path` may be empty (no file). Errors name the file and line, or the --set argument.
Status apply_run_settings(const std::string& config_path, const std::vector<std::string>& settings,
                          engine::EngineOptions& engine, fsm::SaeOptions& sae);
// Every engine and SAE key with its current value, one per line (--list-settings).
std::string run_setting_keys(const engine::EngineOptions& engine, const fsm::SaeOptions& sae);

// The exploration mission of a run, "sae" or "fe" (any other strategy is refused), reserved for
// snapshots of the engine's map with the base's footprint; fe_time_limit_s caps FE's exploration
// (SAE's cap is max_discovery_s in its options). `mission` points at the one reserved.
Status reserve_exploration_mission(const std::string& strategy, const algos::OccupancyOptions& map,
                                   fsm::SaeOptions sae_options, double footprint_radius_m,
                                   double fe_time_limit_s, fsm::SaeMission& sae, fsm::FeMission& fe,
                                   fsm::Mission*& mission);

}  // namespace sae::tools
