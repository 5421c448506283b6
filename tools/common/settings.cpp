#include "tools/common/settings.hpp"

#include "engine/exploration_mission.hpp"

namespace sae::tools {

Status apply_run_settings(const std::string& config_path, const std::vector<std::string>& settings,
                          engine::EngineOptions& engine, fsm::SaeOptions& sae) {
  if (!config_path.empty()) {
    const Status s = engine::apply_config_file(config_path, engine);
    if (!s) return s;
  }
  for (const std::string& kv : settings) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) return Status::error("--set " + kv + ": expected KEY=VALUE");
    const std::string key = kv.substr(0, eq);
    const Status s =
        key.rfind("sae.", 0) == 0
            ? fsm::apply_sae_setting(key, kv.substr(eq + 1), sae, "--set " + kv)
            : engine::apply_config_value(key, kv.substr(eq + 1), engine, "--set " + kv);
    if (!s) return s;
  }
  return Status::ok();
}

std::string run_setting_keys(const engine::EngineOptions& engine, const fsm::SaeOptions& sae) {
  return engine::config_keys(engine) + fsm::sae_setting_keys(sae);
}

Status reserve_exploration_mission(const std::string& strategy, const algos::OccupancyOptions& map,
                                   fsm::SaeOptions sae_options, double footprint_radius_m,
                                   double fe_time_limit_s, fsm::SaeMission& sae, fsm::FeMission& fe,
                                   fsm::Mission*& mission) {
  return engine::reserve_exploration_mission(strategy, map, sae_options, footprint_radius_m,
                                             fe_time_limit_s, sae, fe, mission);
}

}  // namespace sae::tools
