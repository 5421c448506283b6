#pragma once
// The settings of a run in one registry: the engine's keys (engine.*, map.*, visual.*, ...) and
// the exploration mission's (explore.*, fe.*, sae.*), each declared by the options struct that
// owns it. The command line, configuration files and replay logs all go through it.
#include <functional>
#include <string>

#include "engine/engine_options.hpp"
#include "fsm/missions/mission_options.hpp"
#include "hal/support/settings_registry.hpp"
#include "hal/support/status.hpp"

namespace sae::engine {

// Declares every key of both into `registry`, bound to these options.
void declare_run_settings(EngineOptions& engine, fsm::MissionOptions& mission,
                          SettingsRegistry& registry);
// One `key = value`; `where` names it in errors ("file.conf:3", "--set KEY=VALUE").
Status apply_run_setting(const std::string& key, const std::string& value, const std::string& where,
                         EngineOptions& engine, fsm::MissionOptions& mission);
// Every key of both with its value: what --list-settings prints and --config reads back. `also`
// declares a tool's own keys beside them (sae-sim's sim.faults.*), bound to the tool's options.
std::string run_settings_text(const EngineOptions& engine, const fsm::MissionOptions& mission,
                              const std::function<void(SettingsScope root)>& also = {});

}  // namespace sae::engine
