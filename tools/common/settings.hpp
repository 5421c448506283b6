#pragma once
// The settings of a run, shared by every tool that runs the engine (sae-sim, sae-run): a
// configuration file of `key = value` lines, then each --set KEY=VALUE in order; keys starting
// with "sae." set the SAE mission, every other key the engine.
#include <string>
#include <vector>

#include "engine/engine_options.hpp"
#include "fsm/sae_options.hpp"
#include "hal/core/status.hpp"

namespace sae::tools {

// `config_path` may be empty (no file). Errors name the file and line, or the --set argument.
Status apply_run_settings(const std::string& config_path, const std::vector<std::string>& settings,
                          engine::EngineOptions& engine, fsm::SaeOptions& sae);
// Every engine and SAE key with its current value, one per line (--list-settings).
std::string run_setting_keys(const engine::EngineOptions& engine, const fsm::SaeOptions& sae);

}  // namespace sae::tools
