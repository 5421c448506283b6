#include "tools/common/settings.hpp"

#include "engine/exploration_mission.hpp"

namespace sae::tools {

namespace {

// One key, the mission's (sae.*) or the engine's: the keys run_setting_keys() lists.
Status apply_run_setting(const std::string& key, const std::string& value, const std::string& where,
                         engine::EngineOptions& engine, fsm::SaeOptions& sae) {
  return key.rfind("sae.", 0) == 0 ? fsm::apply_sae_setting(key, value, sae, where)
                                   : engine::apply_config_value(key, value, engine, where);
}

}  // namespace

Status apply_run_settings(const std::string& config_path, const std::vector<std::string>& settings,
                          engine::EngineOptions& engine, fsm::SaeOptions& sae) {
  if (!config_path.empty()) {
    // The file takes every key --set takes (it refused the sae.* ones before: issue 19).
    const Status s = engine::read_config_lines(
        config_path,
        [&](const std::string& key, const std::string& value, const std::string& where) {
          return apply_run_setting(key, value, where, engine, sae);
        });
    if (!s) return s;
  }
  for (const std::string& kv : settings) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) return Status::error("--set " + kv + ": expected KEY=VALUE");
    const Status s =
        apply_run_setting(kv.substr(0, eq), kv.substr(eq + 1), "--set " + kv, engine, sae);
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
