#include "engine/run_settings.hpp"

namespace sae::engine {

void declare_run_settings(EngineOptions& engine, fsm::MissionOptions& mission,
                          SettingsRegistry& registry) {
  engine.declare_settings(registry.root());
  mission.declare_settings(registry.root());
}

Status apply_run_setting(const std::string& key, const std::string& value, const std::string& where,
                         EngineOptions& engine, fsm::MissionOptions& mission) {
  SettingsRegistry registry;
  declare_run_settings(engine, mission, registry);
  return registry.apply(key, value, where);
}

std::string run_settings_text(const EngineOptions& engine, const fsm::MissionOptions& mission,
                              const std::function<void(SettingsScope root)>& also) {
  EngineOptions engine_copy = engine;
  fsm::MissionOptions mission_copy = mission;
  SettingsRegistry registry;
  declare_run_settings(engine_copy, mission_copy, registry);
  if (also) also(registry.root());
  return registry.text();
}

}  // namespace sae::engine
